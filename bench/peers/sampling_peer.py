"""PyTorch peers of bench/sampling (run by bench/sampling/run.sh).

  sampling_peer.py write DIR           writes the benchmark inputs (seeded) as
                                       raw little-endian float32 files
  sampling_peer.py time DIR --threads N
                                       times the PyTorch peers on those inputs,
                                       prints JSON {name: median seconds}
  sampling_peer.py table OURS PEER     prints the ratio table from Google
                                       Benchmark's JSON and the peer JSON

Inputs, SphereOcc's shapes (docs/spec.md §4): per lifting level l = 0, 1, 2
(voxels 100x100x8 / 50x50x4 / 25x25x2, D = 64 / 128 / 256, 8 heads, 1 level,
K = 2 / 4 / 8 points, value maps 64x312 / 32x156 / 16x78), the sampling
locations are the voxel centres projected into the ERP image (docs/spec.md §1)
plus N(0, 2 px) offsets, attention weights a softmax over the points. The
bilinear benchmark samples the level's D-channel map at head 0's points
(grid [1, Q, K, 2]). DCN: ResNet-101 stage 3 (256 channels at 32x156) and
stage 4 (512 at 16x78), 3x3, pad 1; offsets and masks (after the sigmoid) come
from a 3x3 convolution of the input, as ModulatedDeformConv2dPack makes them.

Peers, at their best: torch.no_grad, torch.set_num_threads(N), and the caller
sets MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000; times are medians
of 51 runs (geometry_erp.median_time). MSDA: mmcv's
multi_scale_deformable_attn_pytorch (tools/sampling_msda.py; contiguous and
channels_last value maps, the faster counts; the grid 2 s - 1 is part of the
timed call). Bilinear: F.grid_sample on NCHW and channels_last input,
the faster counts. DCN: torchvision.ops.deform_conv2d, and an im2col made of
grid_sample followed by a matmul.
"""
import json
import math
import os
import sys

import numpy as np

from geometry_erp import median_time  # noqa: E402  (bench/peers is on the path)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from sampling_msda import msda_from_grids  # noqa: E402  mmcv's algorithm, shared with the test oracle

LEVELS = [  # voxels (x, y, z), D, points, value map (h, w)
    ((100, 100, 8), 64, 2, (64, 312)),
    ((50, 50, 4), 128, 4, (32, 156)),
    ((25, 25, 2), 256, 8, (16, 78)),
]
STAGES = [(3, 256, (32, 156)), (4, 512, (16, 78))]
HEADS = 8
PHI_MIN, PHI_MAX = -0.815, math.pi / 2


def reference_points(voxels):
    """Voxel centres over [-50, 50]^2 x [-5, 3], (z, y, x) order with x fastest,
    projected to normalised ERP coordinates s = (u / W, v / H)."""
    nx, ny, nz = voxels
    z, y, x = np.meshgrid((np.arange(nz) + 0.5) * 8 / nz - 5, (np.arange(ny) + 0.5) * 100 / ny - 50,
                          (np.arange(nx) + 0.5) * 100 / nx - 50, indexing="ij")
    theta = np.arctan2(y, x)
    phi = np.arctan2(z, np.hypot(x, y))
    return np.stack([(theta + np.pi) / (2 * np.pi), (PHI_MAX - phi) / (PHI_MAX - PHI_MIN)], axis=-1).reshape(-1, 2)


def save(directory, name, array):
    np.ascontiguousarray(array, dtype="<f4").tofile(os.path.join(directory, name + ".f32"))


def load(directory, name, shape):
    data = np.fromfile(os.path.join(directory, name + ".f32"), dtype="<f4")
    if data.size != math.prod(shape):
        raise SystemExit(f"{name}.f32 has {data.size} floats, expected {shape}")
    return data.reshape(shape)


def write(directory):
    import torch
    rng = np.random.default_rng(2024)
    for level, (voxels, dim, points, (h, w)) in enumerate(LEVELS):
        q = math.prod(voxels)
        ref = reference_points(voxels)
        offsets = rng.normal(0, 2, size=(q, HEADS, 1, points, 2)) / np.array([w, h])
        loc = ref[:, None, None, None, :] + offsets
        logits = rng.standard_normal((q, HEADS, 1, points))
        attn = np.exp(logits) / np.exp(logits).sum(-1, keepdims=True)
        save(directory, f"msda{level}_value", rng.standard_normal((h * w, HEADS, dim // HEADS)))
        save(directory, f"msda{level}_loc", loc)
        save(directory, f"msda{level}_attn", attn)
        save(directory, f"grid{level}_map", rng.standard_normal((dim, h, w)))  # NCHW
    for stage, channels, (h, w) in STAGES:
        x = torch.from_numpy(rng.standard_normal((1, channels, h, w)).astype(np.float32))
        w_offset = torch.from_numpy((rng.standard_normal((27, channels, 3, 3)) * 0.5 / math.sqrt(9 * channels))
                                    .astype(np.float32))
        with torch.no_grad():
            o = torch.nn.functional.conv2d(x, w_offset, padding=1)
        o1, o2, m = torch.chunk(o, 3, dim=1)  # ModulatedDeformConv2dPack's split
        save(directory, f"dcn{stage}_input", x.numpy())  # NCHW
        save(directory, f"dcn{stage}_offset", torch.cat((o1, o2), dim=1).numpy())
        save(directory, f"dcn{stage}_mask", torch.sigmoid(m).numpy())
        save(directory, f"dcn{stage}_weight", rng.standard_normal((channels, channels, 3, 3)) / math.sqrt(9 * channels))


def dcn_grid_sample(x, offset, mask, weight):
    """DCNv2 from grid_sample: every tap's samples (mmcv's rule is zero
    padding with bilinear weights), times the mask, then one matmul."""
    import torch
    import torch.nn.functional as F
    n, c, h, w = x.shape
    co, _, kh, kw = weight.shape
    ho, wo = offset.shape[2:]
    taps = kh * kw
    ky, kx = torch.meshgrid(torch.arange(kh) - 1, torch.arange(kw) - 1, indexing="ij")
    base_y = torch.arange(ho).view(1, ho, 1) + ky.reshape(taps, 1, 1)
    base_x = torch.arange(wo).view(1, 1, wo) + kx.reshape(taps, 1, 1)
    off = offset.view(n, taps, 2, ho, wo)
    y = base_y + off[:, :, 0]
    xx = base_x + off[:, :, 1]
    grid = torch.stack([(2 * xx + 1) / w - 1, (2 * y + 1) / h - 1], dim=-1).view(n, taps * ho, wo, 2)
    cols = F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    cols = cols.view(n, c, taps, ho * wo) * mask.view(n, 1, taps, ho * wo)
    return torch.matmul(weight.view(co, c * taps), cols.view(n, c * taps, ho * wo)).view(n, co, ho, wo)


def time_peers(directory, threads):
    import torch
    import torch.nn.functional as F
    import torchvision
    torch.set_num_threads(threads)
    results = {}
    with torch.no_grad():
        for level, (voxels, dim, points, (h, w)) in enumerate(LEVELS):
            q = math.prod(voxels)
            value = torch.from_numpy(load(directory, f"msda{level}_value", (1, h * w, HEADS, dim // HEADS)))
            loc = torch.from_numpy(load(directory, f"msda{level}_loc", (1, q, HEADS, 1, points, 2)))
            attn = torch.from_numpy(load(directory, f"msda{level}_attn", (1, q, HEADS, 1, points)))
            for layout in (False, True):
                results[f"msda/{level}/{'channels_last' if layout else 'contiguous'}"] = median_time(
                    lambda: msda_from_grids(value, [(h, w)], 2 * loc - 1, attn, layout))
            grid = (2 * loc[:, :, 0, 0] - 1).contiguous()  # [1, Q, K, 2], head 0's points
            nchw = torch.from_numpy(load(directory, f"grid{level}_map", (1, dim, h, w)))
            nhwc = nchw.contiguous(memory_format=torch.channels_last)
            for name, inp in (("contiguous", nchw), ("channels_last", nhwc)):
                results[f"grid_sample/{level}/{name}"] = median_time(
                    lambda: F.grid_sample(inp, grid, mode="bilinear", padding_mode="zeros", align_corners=False))
        for stage, channels, (h, w) in STAGES:
            x = torch.from_numpy(load(directory, f"dcn{stage}_input", (1, channels, h, w)))
            offset = torch.from_numpy(load(directory, f"dcn{stage}_offset", (1, 18, h, w)))
            mask = torch.from_numpy(load(directory, f"dcn{stage}_mask", (1, 9, h, w)))
            weight = torch.from_numpy(load(directory, f"dcn{stage}_weight", (channels, channels, 3, 3)))
            results[f"dcn/{stage}/torchvision"] = median_time(
                lambda: torchvision.ops.deform_conv2d(x, offset, weight, None, padding=1, mask=mask))
            results[f"dcn/{stage}/grid_sample_im2col"] = median_time(lambda: dcn_grid_sample(x, offset, mask, weight))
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

    stream = ours.get("BM_stream_triad")
    bandwidth = stream["bytes_per_second"] if stream else float("nan")
    print(f"memory bandwidth (stream triad, same run): {bandwidth / 1e9:.1f} GB/s")
    print(f"{'kernel':<34} {'ours ms':>9} {'peer ms':>9} {'ratio':>7} {'target':>7} {'GB/s':>6} {'% bw':>5}  peer")
    rows = []
    for level in range(3):
        rows.append((f"MSDA level {level}", f"BM_msda/level:{level}", [f"msda/{level}/contiguous",
                                                                      f"msda/{level}/channels_last"], 30))
    for level in range(3):
        for layout in ("channels_first", "channels_last"):
            rows.append((f"bilinear level {level} {layout}", f"BM_grid_sample/level:{level}/{layout}",
                         [f"grid_sample/{level}/contiguous", f"grid_sample/{level}/channels_last"], 2))
    for stage, _, _ in STAGES:
        rows.append((f"DCNv2 stage {stage} vs torchvision", f"BM_dcn/stage:{stage}", [f"dcn/{stage}/torchvision"], 5))
        rows.append((f"DCNv2 stage {stage} vs grid_sample+mm", f"BM_dcn/stage:{stage}",
                     [f"dcn/{stage}/grid_sample_im2col"], None))
        rows.append((f"DCNv2 bf16 stage {stage} vs torchvision", f"BM_dcn_bf16/stage:{stage}",
                     [f"dcn/{stage}/torchvision"], None))
    for label, key, peers, target in rows:
        if key not in ours:
            continue
        ours_s = seconds(ours[key])
        best = min(peers, key=lambda p: peer.get(p, float("inf")))
        peer_s = peer.get(best, float("nan"))
        ratio = peer_s / ours_s
        gbs = ours[key].get("bytes_per_second", float("nan")) / 1e9
        goal = f"{target}x" if target else "-"
        print(f"{label:<34} {ours_s * 1e3:>9.3f} {peer_s * 1e3:>9.3f} {ratio:>6.1f}x {goal:>7} {gbs:>6.1f} "
              f"{100 * gbs * 1e9 / bandwidth:>4.0f}%  {best}")
    for key in sorted(ours):
        if key.startswith("BM_msda_wrap"):
            print(f"{key:<34} {seconds(ours[key]) * 1e3:>9.3f}   (ours only: the wrap mode has no PyTorch peer)")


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
