"""End-to-end test of sphereocc-360: usage: sphereocc_360_test.py SPHEREOCC_360.

Every operation runs on seeded PPM panoramas and is compared with the numpy
reference of tools/spherical_image_oracle.py on the pixels it marks
comparable (one 8-bit level); the cube layouts hold the same faces; the
perspective mask is the reference's coverage; resample defaults to the
network camera. Bad files exit 1 naming the file; bad usage exits 2. Exits 1
on failure.
"""
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
import cli_checks  # noqa: E402
import spherical_image_oracle as ref  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run
DEG = np.pi / 180


def write_ppm(path, img):
    with open(path, "wb") as f:
        f.write(f"P6\n{img.shape[1]} {img.shape[0]}\n255\n".encode())
        f.write(np.ascontiguousarray(img, np.uint8).tobytes())


def read_pnm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(maxsplit=4)
    w, h = int(parts[1]), int(parts[2])
    c = 3 if parts[0] == b"P6" else 1
    return np.frombuffer(parts[4], np.uint8)[: w * h * c].reshape(h, w, c)


def agrees(what, ours, expected, ok, min_share=0.5):
    check(ours.shape == expected.shape, f"{what}: shape {ours.shape} vs {expected.shape}")
    if ours.shape != expected.shape:
        return
    want = np.clip(np.floor(expected + 0.5), 0, 255)
    worst = np.abs(ours.astype(np.int64) - want)[ok].max()
    print(f"{what}: max |ours - reference| = {worst} on {ok.mean():.0%} of the pixels")
    check(ok.mean() >= min_share, f"{what}: only {ok.mean():.0%} comparable")
    check(worst <= 1, f"{what}: differs by {worst}")


def main():
    rng = np.random.default_rng(5)
    pano = rng.integers(0, 256, (64, 128, 3)).astype(np.uint8)
    src = pano.astype(np.float64)
    with tempfile.TemporaryDirectory() as tmp:
        path = lambda n: os.path.join(tmp, n)
        write_ppm(path("pano.ppm"), pano)

        r = run("e2c", "--in", path("pano.ppm"), "--out", path("cube.ppm"), "--face", "32", "--threads", "2")
        check("e2c:" in r.stdout and "32 px faces" in r.stdout, f"e2c says: {r.stdout}")
        horizon = read_pnm(path("cube.ppm"))
        agrees("e2c horizon", horizon, *ref.e2c(src, 32))
        run("e2c", "--in", path("pano.ppm"), "--out", path("dice.ppm"), "--face", "32", "--layout", "dice")
        dice = read_pnm(path("dice.ppm"))
        cells = [(1, 1), (2, 1), (3, 1), (0, 1), (1, 0), (1, 2)]  # F R B L U D: (column, row)
        for f, (cx, cy) in enumerate(cells):
            check(np.array_equal(dice[cy * 32:(cy + 1) * 32, cx * 32:(cx + 1) * 32], horizon[:, f * 32:(f + 1) * 32]),
                  f"dice cell of face {f} differs from the horizon's")
        run("e2c", "--in", path("pano.ppm"), "--out", path("face.ppm"), "--face", "32", "--layout", "dict")
        for f, letter in enumerate("FRBLUD"):
            check(np.array_equal(read_pnm(path(f"face_{letter}.ppm")), horizon[:, f * 32:(f + 1) * 32]),
                  f"dict face {letter} differs")
        run("e2c", "--in", path("pano.ppm"), "--out", path("list.ppm"), "--face", "32", "--layout", "list")
        check(np.array_equal(read_pnm(path("list_4.ppm")), horizon[:, 128:160]), "list face 4 (U) differs")

        r = run("c2e", "--in", path("cube.ppm"), "--out", path("back.ppm"), "--size", "128,64")
        out, ok = ref.c2e(horizon.astype(np.float64), 128, 64)
        agrees("c2e", read_pnm(path("back.ppm")), out, ok)
        run("c2e", "--in", path("face.ppm"), "--out", path("back_dict.ppm"), "--layout", "dict", "--size", "128,64")
        check(np.array_equal(read_pnm(path("back_dict.ppm")), read_pnm(path("back.ppm"))), "c2e dict != horizon")

        view = ("--fov", "100,70", "--yaw", "30", "--pitch", "-20", "--roll", "10")
        run("e2p", "--in", path("pano.ppm"), "--out", path("view.ppm"), "--size", "48,32", *view, "--mode", "bicubic")
        agrees("e2p bicubic", read_pnm(path("view.ppm")),
               *ref.e2p(src, 48, 32, 100 * DEG, 70 * DEG, 30 * DEG, -20 * DEG, 10 * DEG, "bicubic"))
        persp = rng.integers(0, 256, (32, 48, 3)).astype(np.uint8)
        write_ppm(path("persp.ppm"), persp)
        r = run("p2e", "--in", path("persp.ppm"), "--out", path("p2e.ppm"), "--size", "128,64", "--mask",
                path("mask.pgm"), *view)
        check("covers" in r.stdout, f"p2e says: {r.stdout}")
        out, ok, covered = ref.p2e(persp.astype(np.float64), 128, 64, 100 * DEG, 70 * DEG, 30 * DEG, -20 * DEG,
                                   10 * DEG)
        agrees("p2e", read_pnm(path("p2e.ppm")), out, ok)
        mask = read_pnm(path("mask.pgm"))[..., 0]
        check(np.array_equal((mask == 255)[ok], covered[ok]), "p2e mask differs from the reference's coverage")

        run("rotate", "--in", path("pano.ppm"), "--out", path("rot.ppm"), "--yaw", "40", "--pitch", "15", "--roll",
            "-25", "--mode", "nearest")
        agrees("rotate nearest", read_pnm(path("rot.ppm")), *ref.rotate(src, 40 * DEG, 15 * DEG, -25 * DEG, "nearest"))

        big = rng.integers(0, 256, (1040, 2080, 3)).astype(np.uint8)
        write_ppm(path("big.ppm"), big)
        r = run("resample", "--in", path("big.ppm"), "--out", path("net.ppm"))
        check("2496x512x3" in r.stdout and "-46.70, 90.00" in r.stdout, f"resample says: {r.stdout}")
        net = read_pnm(path("net.ppm"))
        check(net.shape == (512, 2496, 3), f"resample default size {net.shape}")
        run("resample", "--in", path("pano.ppm"), "--out", path("small.ppm"), "--size", "50,12")
        agrees("resample area", read_pnm(path("small.ppm")),
               *ref.resample(src, ref.FULL, 50, 12, (-0.815, np.pi / 2)))
        run("resample", "--in", path("small.ppm"), "--range", "spheriverse", "--out", path("up.ppm"), "--size",
            "100,50", "--out-range", "-90,90")
        up = read_pnm(path("up.ppm"))
        check(up[-5:].max() == 0, "rows below the network camera's range are not zeros")

        run("e2c", "--in", path("pano.ppm"), "--out", path("x.png"))
        with open(path("x.png"), "rb") as f:
            check(f.read(8) == b"\x89PNG\r\n\x1a\n", "e2c did not write a PNG")
        run("e2c", "--in", path("none.ppm"), "--out", path("x.ppm"), code=1, contains="none.ppm")
        run("e2c", "--in", path("pano.ppm"), "--out", path("x.bmp"), code=1, contains="x.bmp")
        run("c2e", "--in", path("pano.ppm"), "--out", path("x.ppm"), code=1, contains="pano.ppm")
        run("warp", "--in", path("pano.ppm"), "--out", path("x.ppm"), code=2, contains="unknown operation")
        run("e2p", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--fov", "180,90", code=2, contains="--fov")
        run("e2p", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--mode", "cubic", code=2, contains="cubic")
        run("resample", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--range", "10,-10", code=2,
            contains="--range")
        run("rotate", "--in", path("pano.ppm"), code=2, contains="--out")
        run(code=2, contains="needs an operation: e2c, c2e, e2p, p2e, rotate or resample")
        run("rotate", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--size", "8,8", code=2,
            contains="unknown argument --size of rotate")
        run("e2p", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--yaw", "nan", code=2,
            contains="--yaw needs a finite number, got 'nan'")
        run("c2e", "--in", path("pano.ppm"), "--out", path("x.ppm"), "--size", "0,8", code=2, contains="--size needs")
        CHECKS.help_and_version(options=("--in A", "--out B", "--face N", "--layout", "--size W,H", "--out-range"))
        for op, own in [("e2c", "--face N"), ("c2e", "--layout"), ("e2p", "--fov H,V"), ("p2e", "--mask M"),
                        ("rotate", "--yaw D"), ("resample", "--out-range")]:
            CHECKS.help_and_version(op, options=("--in A", "--out B", "--mode", "--range", "--threads N", own))
    CHECKS.finish()


if __name__ == "__main__":
    main()
