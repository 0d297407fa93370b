"""PyTorch peers of bench/sampling/dcnv3_bench.cpp (run by
bench/sampling/run_dcnv3.sh).

  sampling_dcnv3_peer.py write DIR             writes the inputs (seeded) as
                                               raw little-endian float32 files
  sampling_dcnv3_peer.py time DIR --threads N  times the peers on them, prints
                                               JSON {name: median seconds}
  sampling_dcnv3_peer.py table OURS PEER       prints the ratio table from
                                               Google Benchmark's JSON and the
                                               peer JSON

Shapes: InternImage-T's four stages at a 2496 x 512 input (stride 4, 8, 16,
32): 128x624x64 in 4 groups, 64x312x128 in 8, 32x156x256 in 16, 16x78x512
in 32; kernel 3, pad 1. Core inputs: the map N(0, 1), offsets N(0, 2)
pixels, masks a softmax over each group's 9 points. Module: upstream's DCNv3
with random weights (tools/sampling_dcnv3.py's random_module: offsets of
about a pixel) on an N(0, 1) map.

Peers, at their best: torch.no_grad, torch.set_num_threads(N), the caller
sets MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000; medians of 11
runs. Core: dcnv3_core_pytorch as upstream writes it (our transcription,
tools/sampling_dcnv3.py: the same torch ops) and a variant that hands
grid_sample channels_last maps; the faster counts. Module: upstream's
DCNv3_pytorch (the DCNv3 module with the PyTorch core; the other core is
CUDA only).
"""
import json
import os
import sys

import numpy as np

from geometry_erp import median_time  # noqa: E402  (bench/peers is on the path)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import sampling_dcnv3 as oracle  # noqa: E402  the test oracle's transcription

STAGES = [(64, 4, 128, 624), (128, 8, 64, 312), (256, 16, 32, 156), (512, 32, 16, 78)]  # C, G, H, W
REPEATS = 11


def save(directory, name, array):
    np.ascontiguousarray(array, dtype="<f4").tofile(os.path.join(directory, name + ".f32"))


def load(directory, name, shape):
    data = np.fromfile(os.path.join(directory, name + ".f32"), dtype="<f4")
    if data.size != np.prod(shape):
        raise SystemExit(f"{name}.f32 has {data.size} floats, expected {shape}")
    return data.reshape(shape)


def write(directory):
    rng = np.random.default_rng(2025)
    for i, (c, g, h, w) in enumerate(STAGES):
        save(directory, f"dcnv3_{i}_input", rng.standard_normal((1, h, w, c)))
        save(directory, f"dcnv3_{i}_offset", oracle.random_offsets(rng, (1, h, w, g * 18), np.float32))
        save(directory, f"dcnv3_{i}_mask", oracle.random_masks(rng, 1, h, w, g, 9, np.float32))
        module = oracle.random_module(c, g, 100 + i)
        for key, value in module.state_dict().items():
            save(directory, f"dcnv3m_{i}_{key}", value.numpy())
        save(directory, f"dcnv3m_{i}_input", rng.standard_normal((1, h, w, c)))


def core_channels_last(x, offset, mask, group):
    """dcnv3_core_pytorch with the padded map handed to grid_sample as
    channels_last [N G, C/G, H, W] instead of a transposed copy."""
    import torch
    import torch.nn.functional as F
    xp = F.pad(x, [0, 0, 1, 1, 1, 1])
    n, h_in, w_in, c = xp.shape
    _, h, w, _ = offset.shape
    loc = oracle.sampling_locations(h_in, w_in, h, w, offset, (3, 3), (1, 1), (1, 1), group, 1.0, 0)
    v = xp.view(n, h_in, w_in, group, c // group).permute(0, 3, 4, 1, 2).reshape(n * group, c // group, h_in, w_in)
    v = v.contiguous(memory_format=torch.channels_last)
    grid = (2 * loc - 1).view(n, h * w, group, 9, 2).transpose(1, 2).flatten(0, 1)
    sampled = F.grid_sample(v, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    m = mask.view(n, h * w, group, 9).transpose(1, 2).reshape(n * group, 1, h * w, 9)
    return (sampled * m).sum(-1).view(n, c, h * w).transpose(1, 2).reshape(n, h, w, c)


def time_peers(directory, threads):
    import torch
    torch.set_num_threads(threads)
    results = {}
    with torch.no_grad():
        for i, (c, g, h, w) in enumerate(STAGES):
            x = torch.from_numpy(load(directory, f"dcnv3_{i}_input", (1, h, w, c)))
            offset = torch.from_numpy(load(directory, f"dcnv3_{i}_offset", (1, h, w, g * 18)))
            mask = torch.from_numpy(load(directory, f"dcnv3_{i}_mask", (1, h, w, g * 9)))
            results[f"core/{i}/upstream"] = median_time(
                lambda: oracle.dcnv3_core(x, offset, mask, (3, 3), (1, 1), (1, 1), (1, 1), g, 1.0, 0), REPEATS)
            results[f"core/{i}/channels_last"] = median_time(lambda: core_channels_last(x, offset, mask, g), REPEATS)
            module = oracle.DCNv3(c, g)
            module.load_state_dict({key: torch.from_numpy(load(directory, f"dcnv3m_{i}_{key}", tuple(v.shape)))
                                    for key, v in module.state_dict().items()})
            module.eval()
            xm = torch.from_numpy(load(directory, f"dcnv3m_{i}_input", (1, h, w, c)))
            results[f"module/{i}"] = median_time(lambda: module(xm), REPEATS)
    json.dump(results, sys.stdout, indent=1)


def table(ours_json, peer_json):
    with open(ours_json) as f:
        ours = {}
        for b in json.load(f)["benchmarks"]:
            if b.get("aggregate_name") == "median":
                ours[b["run_name"].removesuffix("/real_time")] = b
    with open(peer_json) as f:
        peer = json.load(f)

    def seconds(b):
        return b["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]

    print(f"{'kernel':<30} {'ours ms':>9} {'peer ms':>9} {'ratio':>7} {'target':>7}  peer")
    for i, (c, g, h, w) in enumerate(STAGES):
        shape = f"{h}x{w}x{c} G{g}"
        for label, key, peers, target in ((f"core {shape}", f"BM_dcnv3/stage:{i + 1}",
                                           [f"core/{i}/upstream", f"core/{i}/channels_last"], 20),
                                          (f"module {shape}", f"BM_dcnv3_module/stage:{i + 1}", [f"module/{i}"], 5)):
            if key not in ours:
                continue
            ours_s = seconds(ours[key])
            best = min(peers, key=lambda p: peer.get(p, float("inf")))
            peer_s = peer.get(best, float("nan"))
            print(f"{label:<30} {ours_s * 1e3:>9.3f} {peer_s * 1e3:>9.3f} {peer_s / ours_s:>6.1f}x {target:>6}x  {best}")
    for key in sorted(ours):
        if key.startswith("BM_dcnv3_wrap"):
            print(f"{key:<30} {seconds(ours[key]) * 1e3:>9.3f}   (ours only: upstream has no wrap)")


def main():
    command = sys.argv[1] if len(sys.argv) > 1 else ""
    if command == "write" and len(sys.argv) == 3:
        write(sys.argv[2])
    elif command == "time" and len(sys.argv) == 5 and sys.argv[3] == "--threads":
        time_peers(sys.argv[2], int(sys.argv[4]))
    elif command == "table" and len(sys.argv) == 4:
        table(sys.argv[2], sys.argv[3])
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main()
