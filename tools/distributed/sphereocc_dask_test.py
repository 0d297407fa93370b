"""Test of the Dask driver: usage: sphereocc_dask_test.py SPHEREOCC_RUN SPHEREOCC_EVAL SPHEREOCC_SIM.

sphereocc-sim makes a small synthetic dataset (4 frames of the demo's
1248 x 256 input, seeds 1..4, images/ and SurroundOcc ground truth gt/), the
PyTorch reference the demo's tiny weights. The driver runs it on a
LocalCluster of 2 workers in 3 shards, with a sphereocc-run wrapper that
fails the first attempt of shard 2 (so the retry is exercised), and must
give predictions identical to one sphereocc-run over the directory and a
merged report identical byte for byte to one sphereocc-eval over all frames.
A shard that keeps failing (retries 0; rerun over the finished output, so
the other shards skip every frame) makes the driver exit 1 naming it.
Exits 1 on failure.
"""
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(ROOT, "apps"))
import cli_checks  # noqa: E402

RUN, EVAL, SIM = (os.path.abspath(p) for p in sys.argv[1:4])
CHECKS = cli_checks.Checks(os.path.join(HERE, "sphereocc_dask.py"))
check = CHECKS.check


def files(d):
    return {os.path.relpath(os.path.join(r, n), d): open(os.path.join(r, n), "rb").read()
            for r, _, names in os.walk(d) for n in names}


def driver(*args):
    return subprocess.run([sys.executable, CHECKS.program, *args], capture_output=True, text=True)


def main():
    with tempfile.TemporaryDirectory() as tmp:
        weights = os.path.join(tmp, "tiny.safetensors")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        os.path.join(ROOT, "apps/demo/demo_config.json"), "--seed", "7", "--write-weights", weights],
                       check=True, capture_output=True)
        images, gt = os.path.join(tmp, "data", "images"), os.path.join(tmp, "data", "gt")
        os.makedirs(images)
        os.makedirs(gt)
        for seed in range(1, 5):
            frame = os.path.join(tmp, "sim", str(seed))
            subprocess.run([SIM, "--out", frame, "--seed", str(seed), "--width", "1248", "--height", "256", "--quiet"],
                           check=True, capture_output=True)
            shutil.move(os.path.join(frame, "image.png"), os.path.join(images, f"frame{seed}.png"))
            shutil.move(os.path.join(frame, "gt.npy"), os.path.join(gt, f"frame{seed}.npy"))

        # One process each: the reference result.
        single_pred, single_json = os.path.join(tmp, "single_pred"), os.path.join(tmp, "single.json")
        subprocess.run([RUN, "--weights", weights, "--images", images, "--out", single_pred, "--threads", "2", "--quiet"],
                       check=True, capture_output=True)
        subprocess.run([EVAL, "--protocol", "surroundocc", "--gt", gt, "--pred", single_pred, "--json", single_json,
                        "--quiet"], check=True, capture_output=True)

        # sphereocc-run that fails the first attempt of shard 2/3.
        flaky = os.path.join(tmp, "flaky-run")
        marker = os.path.join(tmp, "shard2-failed-once")
        with open(flaky, "w") as f:
            f.write(f"""#!/bin/sh
case "$*" in *"--shard 2/3"*) [ -e {marker} ] || {{ touch {marker}; echo "injected failure" >&2; exit 3; }} ;; esac
exec {RUN} "$@"
""")
        os.chmod(flaky, 0o755)
        out = os.path.join(tmp, "dask")
        r = driver("--weights", weights, "--images", images, "--gt", gt, "--out", out, "--shards", "3",
                   "--workers", "2", "--run", flaky, "--eval", EVAL)
        check(r.returncode == 0, f"driver exit {r.returncode}\n{r.stdout}\n{r.stderr}")
        check(os.path.exists(marker), "shard 2's first attempt failed (the retry was exercised)")
        check("mIoU" in r.stdout, f"the merged table is printed: {r.stdout}")
        check(files(os.path.join(out, "pred")) == files(single_pred), "the predictions equal one sphereocc-run's")
        check(sorted(os.listdir(os.path.join(out, "reports"))) == [f"shard-{k}-of-3.json" for k in (1, 2, 3)],
              "one report per shard")
        merged = os.path.join(out, "report.json")
        check(os.path.exists(merged) and open(merged).read() == open(single_json).read(),
              "the merged report equals one sphereocc-eval over every frame byte for byte")

        # A shard that keeps failing.
        os.remove(marker)
        r = driver("--weights", weights, "--images", images, "--gt", gt, "--out", out,
                   "--shards", "3", "--workers", "2", "--retries", "0", "--run", flaky, "--eval", EVAL)
        check(r.returncode == 1, f"a failing shard makes the driver exit 1, not {r.returncode}")
        check("predicting shard 2/3" in r.stderr and "injected failure" in r.stderr,
              f"the failing shard and its stderr are named: {r.stderr}")
        r = driver("--weights", weights, "--images", images, "--gt", gt, "--out", out, "--run",
                   os.path.join(tmp, "none"))
        check(r.returncode == 2 and "--run" in r.stderr, f"a missing program is a usage error: {r.stderr}")
    CHECKS.finish()


if __name__ == "__main__":
    main()
