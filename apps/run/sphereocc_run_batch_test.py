"""End-to-end test of sphereocc-run's batch mode: usage: sphereocc_run_batch_test.py SPHEREOCC_RUN.

The PyTorch reference writes tiny seeded weights; numpy writes panoramas
(PPM, fixed seeds) into a directory tree with two unreadable frames among
them (a truncated PPM, a .png that is no PNG; an image of another size is
resampled, not a failure). Checks, against sphereocc-run's one-shot output of each
frame (itself checked against the reference by sphereocc_run_test.py):
  - a batch over --images writes every good frame's labels byte for byte
    equal to the one-shot run, at the mirrored path, reports the two bad
    frames by name, counts them and exits 1; a rerun skips what exists;
    --overwrite redoes it; --fail-fast stops at the first failure;
  - --list (paths relative to --images or to the list's directory) and
    --shard k/n (disjoint slices covering every frame);
  - kill and resume: a batch stopped midway by SIGTERM (exits 143 after the
    frame in flight) and by SIGKILL, with a half-written temporary planted,
    then rerun, leaves every output complete and identical to the one-shot
    run and no temporary behind;
  - usage errors exit 2.
Exits 1 on failure.
"""
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run
WIDTH, HEIGHT = 256, 64  # the reference's tiny configuration


def write_ppm(path, rng, width=WIDTH, height=HEIGHT):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    # Smooth colour bands plus noise, so frames differ in more than noise.
    x = np.linspace(0, 2 * np.pi, width)[None, :, None]
    phase = rng.uniform(0, 2 * np.pi, 3)[None, None, :]
    img = 127 + 100 * np.sin(x * rng.integers(1, 4) + phase) + rng.normal(0, 20, (height, width, 3))
    with open(path, "wb") as f:
        f.write(f"P6\n{width} {height}\n255\n".encode() + np.clip(img, 0, 255).astype(np.uint8).tobytes())


def outputs(out_dir):
    """Returns: relative path → bytes of every file under out_dir."""
    found = {}
    for d, _, names in os.walk(out_dir):
        for n in names:
            p = os.path.join(d, n)
            found[os.path.relpath(p, out_dir)] = open(p, "rb").read()
    return found


def main():
    with tempfile.TemporaryDirectory() as tmp:
        weights = os.path.join(tmp, "w.safetensors")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        "tiny", "--seed", "7", "--write-weights", weights], check=True, capture_output=True)
        images = os.path.join(tmp, "images")
        rng = np.random.default_rng(18)
        good = [f"seq_a/f{i:02d}.ppm" for i in range(4)] + [f"seq_b/deeper/f{i:02d}.ppm" for i in range(4, 6)]
        for rel in good:
            write_ppm(os.path.join(images, rel), rng)
        with open(os.path.join(images, "seq_a", "f02x_corrupt.ppm"), "wb") as f:
            f.write(b"P6\n256 64\n255\n" + bytes(100))  # truncated pixels
        with open(os.path.join(images, "seq_b", "broken.png"), "wb") as f:
            f.write(b"not a PNG at all")
        with open(os.path.join(images, "notes.txt"), "w") as f:
            f.write("not an image\n")

        # The oracle: one process per frame.
        want = {}
        for rel in good:
            one = os.path.join(tmp, "one.npy")
            run("--weights", weights, "--image", os.path.join(images, rel), "--out", one, "--threads", "2")
            want[rel[:-len(".ppm")] + ".npy"] = open(one, "rb").read()
        check(len(set(want.values())) > 1, "the frames' predictions differ from each other")

        out = os.path.join(tmp, "out")
        common = ("--weights", weights, "--threads", "2", "--quiet")
        r = run(*common, "--images", images, "--out", out, code=1, contains="8 frames: 6 written, 0 skipped")
        check("f02x_corrupt.ppm" in r.stderr and "broken.png" in r.stderr and "2 failed" in r.stderr,
              f"bad frames reported and counted: {r.stderr}")
        check("shorter than the 49152 bytes declared" in r.stderr, f"the truncation is explained: {r.stderr}")
        check(outputs(out) == want, f"batch outputs equal the one-shot runs: {sorted(outputs(out))}")
        before = os.stat(os.path.join(out, "seq_a", "f00.npy")).st_mtime_ns
        run(*common, "--images", images, "--out", out, code=1, contains="0 written, 6 skipped (output exists), 2 failed")
        check(os.stat(os.path.join(out, "seq_a", "f00.npy")).st_mtime_ns == before, "a skipped output is untouched")
        run(*common, "--images", images, "--out", out, "--overwrite", code=1, contains="6 written, 0 skipped")
        check(outputs(out) == want, "outputs after --overwrite")
        fast = os.path.join(tmp, "fast")
        run(*common, "--images", images, "--out", fast, "--fail-fast", code=1, contains="3 written, 0 skipped (output exists), 1 failed")
        check(sorted(outputs(fast)) == ["seq_a/f00.npy", "seq_a/f01.npy", "seq_a/f02.npy"],
              f"--fail-fast stops at the corrupt frame: {sorted(outputs(fast))}")

        # --list, relative to --images or to the list's own directory.
        listed = os.path.join(tmp, "listed")
        with open(os.path.join(tmp, "list.txt"), "w") as f:
            f.write("# two frames\nseq_b/deeper/f05.ppm\n\n  seq_a/f01.ppm  \n")
        run(*common, "--list", os.path.join(tmp, "list.txt"), "--images", images, "--out", listed)
        check(outputs(listed) == {k: want[k] for k in ("seq_a/f01.npy", "seq_b/deeper/f05.npy")}, "--list --images")
        with open(os.path.join(images, "list.txt"), "w") as f:
            f.write("seq_a/f03.ppm\n")
        listed2 = os.path.join(tmp, "listed2")
        run(*common, "--list", os.path.join(images, "list.txt"), "--out", listed2)
        check(outputs(listed2) == {"seq_a/f03.npy": want["seq_a/f03.npy"]}, "--list relative to its directory")
        for bad_line, problem in (("/abs/f.ppm", "is absolute"), ("../f.ppm", "outside the dataset root")):
            with open(os.path.join(tmp, "bad_list.txt"), "w") as f:
                f.write("seq_a/f00.ppm\n" + bad_line + "\n")
            run(*common, "--list", os.path.join(tmp, "bad_list.txt"), "--out", listed, code=1,
                contains="bad_list.txt:2: ")
            run(*common, "--list", os.path.join(tmp, "bad_list.txt"), "--out", listed, code=1, contains=problem)

        # Shards: disjoint, together every frame.
        for bad in ("seq_a/f02x_corrupt.ppm", "seq_b/broken.png", "list.txt"):
            os.remove(os.path.join(images, bad))
        sharded = os.path.join(tmp, "sharded")
        seen = {}
        for k in (1, 2, 3):
            part = os.path.join(sharded, str(k))
            run(*common, "--images", images, "--out", part, "--shard", f"{k}/3")
            got = outputs(part)
            check(not set(got) & set(seen), f"shard {k}/3 overlaps the others")
            seen.update(got)
        check(seen == want, f"the 3 shards together are every frame: {sorted(seen)}")

        # Kill midway, resume, compare.
        for sig in (signal.SIGTERM, signal.SIGKILL):
            killed = os.path.join(tmp, f"killed_{sig.name}")
            p = subprocess.Popen([CHECKS.program, *common, "--images", images, "--out", killed],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            while p.poll() is None and not any(n.endswith(".npy") for n in outputs(killed)):
                time.sleep(0.002)
            p.send_signal(sig)
            _, err = p.communicate()
            partial = outputs(killed)
            done = [k for k in partial if k.endswith(".npy")]
            print(f"{sig.name}: exit {p.returncode} with {len(done)} of {len(want)} outputs")
            check(0 < len(done) < len(want), f"{sig.name} stopped the batch midway ({len(done)} outputs)")
            check(all(partial[k] == want[k] for k in done), f"every output present after {sig.name} is complete")
            if sig == signal.SIGTERM:
                check(p.returncode == 128 + signal.SIGTERM, f"exit code after SIGTERM: {p.returncode}")
                check("interrupted, rerun the command to resume" in err, f"SIGTERM is announced: {err}")
                check(len(partial) == len(done), f"SIGTERM leaves no temporary: {sorted(partial)}")
            else:
                check(p.returncode == -signal.SIGKILL, f"exit code after SIGKILL: {p.returncode}")
                missing = sorted(set(want) - set(done))[0]
                planted = os.path.join(killed, missing + ".tmp.99999.0")
                os.makedirs(os.path.dirname(planted), exist_ok=True)
                with open(planted, "wb") as f:
                    f.write(want[missing][:100])  # what a writer killed mid-write leaves
            run(*common, "--images", images, "--out", killed,
                contains=f"{len(want)} frames: {len(want) - len(done)} written, {len(done)} skipped")
            check(outputs(killed) == want, f"after {sig.name} and resume every output equals the one-shot run")

        run(*common, "--images", images, "--out", out, "--shard", "0/2", code=2, contains="--shard needs k/n")
        run(*common, "--images", images, "--out", out, "--shard", "3/2", code=2, contains="--shard needs k/n")
        run(*common, "--image", os.path.join(images, good[0]), "--out", out, "--shard", "1/2", code=2,
            contains="--shard needs --images or --list")
        run(*common, "--image", os.path.join(images, good[0]), "--out", out, "--overwrite", code=2,
            contains="--overwrite and --fail-fast need --images or --list")
        run(*common, "--image", os.path.join(images, good[0]), "--images", images, "--out", out, code=2,
            contains="--image names one frame")
        run(*common, "--images", images, "--out", out, "--sparse", "s.npy", code=2, contains="one frame")
        run(*common, "--images", images, "--out", out, "--progress", code=2, contains="exclude each other")
        run(*common, "--images", images, "--out", out, "--overwrite", "--overwrite", code=2,
            contains="--overwrite is given twice")
        run(*common, "--images", os.path.join(tmp, "none"), "--out", out, code=1, contains="none: not a directory")
    CHECKS.finish()


if __name__ == "__main__":
    main()
