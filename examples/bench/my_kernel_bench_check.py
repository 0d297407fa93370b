"""Checks examples/bench: usage: my_kernel_bench_check.py MY_KERNEL_BENCH.

Runs the benchmark briefly at a shape of its own (no timing is asserted:
the machine is shared) and checks the JSON Google Benchmark writes: the
kernel's runs are named after the chosen shape, on 1 and 2 threads, with the
flop count of that shape (2 flops x 4 taps x queries x heads x points x
channels); the FMA peak runs beside them; the printed share of the peak is
the ratio of the two measured figures. Bad shape arguments exit 2.
"""
import json
import os
import re
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402

check, run = CHECKS.check, CHECKS.run


def main():
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "runs.json")
        r = run("--queries=2000", "--map=16x78", "--heads=4", "--dim=16", "--points=3", "--benchmark_min_time=0.01",
                "--benchmark_color=false", f"--benchmark_out={out}", "--benchmark_out_format=json")
        print(r.stdout)
        with open(out) as f:
            runs = {b["name"]: b for b in json.load(f)["benchmarks"]}
        for threads in (1, 2):
            kernel = runs.get(f"BM_deformable_attention/q2000_16x78_m4_d16_p3/{threads}/real_time")
            peak = runs.get(f"BM_fma_peak/{threads}/real_time")
            check(kernel is not None and peak is not None, f"runs on {threads} threads missing: {sorted(runs)}")
            if kernel is None or peak is None:
                continue
            check(kernel["flops_per_run"] == 2 * 4 * 2000 * 4 * 3 * 16, f"flops_per_run {kernel['flops_per_run']}")
            check(kernel["GFLOPS"] > 0 and peak["GFLOPS"] > 0, "GFLOP/s not positive")
            m = re.search(rf"{threads} threads: (\S+) GFLOP/s = (\S+) % of the FMA peak (\S+) GFLOP/s", r.stdout)
            check(m is not None, f"no share of the peak for {threads} threads")
            if m:
                gflops, share, top = (float(g) for g in m.groups())
                check(abs(gflops - kernel["GFLOPS"]) <= 1e-3 * max(1, gflops) and
                      abs(top - peak["GFLOPS"]) <= 1e-3 * max(1, top), "printed figures are not the measured ones")
                check(abs(share - 100 * kernel["GFLOPS"] / peak["GFLOPS"]) <= 0.01, f"share {share} %")
        run("--dim=0", code=2, contains="bad argument --dim=0")
        run("--map=16", code=2, contains="bad argument --map=16")
        run("--bogus=3", code=2, contains="usage")
    CHECKS.finish()


if __name__ == "__main__":
    main()
