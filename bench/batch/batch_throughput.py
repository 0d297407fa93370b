"""Wall time per frame: sphereocc-run's batch mode against one sphereocc-run process per frame.

usage: batch_throughput.py BUILD_DIR [--frames N] [--rounds R] [--threads T]

Makes the demo's tiny weights (apps/demo/demo_config.json, the reference's
seed 7) and N synthetic frames at its input size (sphereocc-sim, 1248 x 256,
seeds 1..N, PNG), then per round, on the same frames: N one-shot runs
(`sphereocc-run --image F --out O`, each loading the weights and planning
the network) and one batch (`sphereocc-run --images DIR --out DIR
--overwrite`). Prints per round the one-shot and batch seconds per frame and
their ratio, then the medians over the rounds.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--frames", type=int, default=8)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    run = os.path.join(a.build, "apps/run/sphereocc-run")
    sim = os.path.join(a.build, "apps/sim/sphereocc-sim")
    with tempfile.TemporaryDirectory() as tmp:
        weights = os.path.join(tmp, "tiny.safetensors")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        os.path.join(ROOT, "apps/demo/demo_config.json"), "--seed", "7", "--write-weights", weights],
                       check=True, capture_output=True)
        images = os.path.join(tmp, "images")
        frames = []
        for seed in range(1, a.frames + 1):
            d = os.path.join(tmp, "sim", str(seed))
            subprocess.run([sim, "--out", d, "--seed", str(seed), "--width", "1248", "--height", "256", "--quiet"],
                           check=True, capture_output=True)
            os.makedirs(images, exist_ok=True)
            frames.append(os.path.join(images, f"frame{seed}.png"))
            os.replace(os.path.join(d, "image.png"), frames[-1])
        threads = ["--threads", str(a.threads)]
        one_shot, batch, ratios = [], [], []
        for r in range(a.rounds):
            t0 = time.perf_counter()
            for f in frames:
                subprocess.run([run, "--weights", weights, "--image", f, "--out", os.path.join(tmp, "one.npy"), *threads],
                               check=True, capture_output=True)
            t1 = time.perf_counter()
            subprocess.run([run, "--weights", weights, "--images", images, "--out", os.path.join(tmp, "batch"),
                            "--overwrite", "--quiet", *threads], check=True, capture_output=True)
            t2 = time.perf_counter()
            one_shot.append((t1 - t0) / len(frames))
            batch.append((t2 - t1) / len(frames))
            ratios.append(batch[-1] / one_shot[-1])
            print(f"round {r + 1}: one-shot {one_shot[-1]:.3f} s/frame, batch {batch[-1]:.3f} s/frame, "
                  f"ratio {ratios[-1]:.3f}", flush=True)
        print(f"median over {a.rounds} rounds of {len(frames)} frames, {a.threads} threads: one-shot "
              f"{statistics.median(one_shot):.3f} s/frame, batch {statistics.median(batch):.3f} s/frame, "
              f"ratio {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    main()
