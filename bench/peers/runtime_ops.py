"""Peer for bench/runtime/ops_bench.cpp: the same ops at the same shapes in
PyTorch at its best here: no_grad, channels_last / channels_last_3d where it
is faster than contiguous (both are timed, the faster is reported), 1 and 2
threads. Run with MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 (see
bench/runtime/run.sh). Prints JSON: {name: {threads: {"seconds", "layout"}}}.
"""
import json
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F


def median_time(fn, min_runs=5, budget=3.0):
    fn()
    times = []
    start = time.perf_counter()
    while len(times) < min_runs or (time.perf_counter() - start < budget and len(times) < 51):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def conv3d(ci, co, d0, d1, d2):
    x = torch.randn(1, ci, d0, d1, d2)
    w = torch.randn(co, ci, 3, 3, 3)
    return {"contiguous": lambda: F.conv3d(x, w, None, 1, 1),
            "channels_last_3d": (lambda xc, wc: lambda: F.conv3d(xc, wc, None, 1, 1))(
                x.to(memory_format=torch.channels_last_3d), w.to(memory_format=torch.channels_last_3d))}


def conv_transpose3d(c, d0, d1, d2):
    x = torch.randn(1, c, d0, d1, d2)
    w = torch.randn(c, c, 2, 2, 2)
    return {"contiguous": lambda: F.conv_transpose3d(x, w, None, stride=2),
            "channels_last_3d": (lambda xc, wc: lambda: F.conv_transpose3d(xc, wc, None, stride=2))(
                x.to(memory_format=torch.channels_last_3d), w.to(memory_format=torch.channels_last_3d))}


def conv2d(c, h, w_):
    x = torch.randn(1, c, h, w_)
    w = torch.randn(c, c, 3, 3)
    b = torch.randn(c)
    return {"contiguous": lambda: F.conv2d(x, w, b, 1, 1),
            "channels_last": (lambda xc, wc: lambda: F.conv2d(xc, wc, b, 1, 1))(
                x.to(memory_format=torch.channels_last), w.to(memory_format=torch.channels_last))}


def linear(rows, k, n):
    x, w, b = torch.randn(rows, k), torch.randn(n, k), torch.randn(n)
    return {"contiguous": lambda: F.linear(x, w, b)}


def conv1x1(ci, co, h, w_):
    x, w, b = torch.randn(1, ci, h, w_), torch.randn(co, ci, 1, 1), torch.randn(co)
    return {"contiguous": lambda: F.conv2d(x, w, b),
            "channels_last": (lambda xc, wc: lambda: F.conv2d(xc, wc, b))(
                x.contiguous(memory_format=torch.channels_last), w.contiguous(memory_format=torch.channels_last))}


def layer_norm(rows, c):
    x, g, b = torch.randn(rows, c), torch.randn(c), torch.randn(c)
    return {"contiguous": lambda: F.layer_norm(x, (c,), g, b, 1e-5)}


BENCHMARKS = {
    "BM_conv3d/enc_l0_64ch_100x100x8": (conv3d, (64, 64, 100, 100, 8), (1, 2)),
    "BM_conv3d/enc_l1_128ch_50x50x4": (conv3d, (128, 128, 50, 50, 4), (1, 2)),
    "BM_conv3d/enc_l2_256ch_25x25x2": (conv3d, (256, 256, 25, 25, 2), (1, 2)),
    "BM_conv3d/dec_64to32_200x200x16": (conv3d, (64, 32, 200, 200, 16), (1, 2)),
    "BM_conv3d/demo_dec_16ch_200x200x16": (conv3d, (16, 16, 200, 200, 16), (1, 2)),
    "BM_conv3d/demo_dec_32to16_200x200x16": (conv3d, (32, 16, 200, 200, 16), (1, 2)),
    "BM_conv_transpose3d/dec_64ch_100x100x8": (conv_transpose3d, (64, 100, 100, 8), (1, 2)),
    "BM_conv2d/fpn_512ch_64x312": (conv2d, (512, 64, 312), (1, 2)),
    "BM_conv2d/fpn_512ch_32x156": (conv2d, (512, 32, 156), (1, 2)),
    "BM_conv2d/fpn_512ch_16x78": (conv2d, (512, 16, 78), (1, 2)),
    "BM_conv2d/resnet_s1_64ch_128x624": (conv2d, (64, 128, 624), (1, 2)),
    "BM_conv2d/resnet_s2_128ch_64x312": (conv2d, (128, 64, 312), (1, 2)),
    "BM_conv2d/demo_s2_32ch_32x156": (conv2d, (32, 32, 156), (1, 2)),
    "BM_conv2d/demo_fpn_64ch_32x156": (conv2d, (64, 32, 156), (1, 2)),
    "BM_linear/lift_80000x64": (linear, (80000, 64, 64), (1, 2)),
    "BM_conv1x1/resnet_s1_256to64_128x624": (conv1x1, (256, 64, 128, 624), (1, 2)),
    "BM_conv1x1/resnet_s1_64to256_128x624": (conv1x1, (64, 256, 128, 624), (1, 2)),
    "BM_conv1x1/resnet_s3_1024to256_32x156": (conv1x1, (1024, 256, 32, 156), (1, 2)),
    "BM_layer_norm/lift_80000x64": (layer_norm, (80000, 64), (1, 2)),
}


def main():
    torch.manual_seed(0)
    out = {}
    with torch.no_grad():
        for name, (make, args, thread_counts) in BENCHMARKS.items():
            variants = make(*args)
            out[name] = {}
            for threads in thread_counts:
                torch.set_num_threads(threads)
                timed = {layout: median_time(fn) for layout, fn in variants.items()}
                best = min(timed, key=timed.get)
                out[name][threads] = {"seconds": timed[best], "layout": best}
            print(name, out[name], file=sys.stderr)
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
