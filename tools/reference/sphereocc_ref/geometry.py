"""Voxel centres, reference points and descriptors of a grid level (docs/spec.md §1-§3).

Frame: x forward, y left, z up, metres. theta = atan2(y, x) in [-pi, pi)
(+pi is returned as -pi), phi = atan2(z, rho) (= asin(z / r); 0 at the
origin). Everything is computed in float64 and rounded once to float32.
Inputs come from a validated Config (finite range, phi_min < phi_max), so
every value is finite; voxels on the z axis and on the -x axis are the
degenerate cases, handled as stated per function.
Orders: "query" order is (z, y, x) flattened with x fastest (upstream's
volume queries); volumes are (C, X, Y, Z).
"""
import math

import torch


def voxel_centres(config, level):
    """Returns: float64 tensors x, y, z of shape (Z, Y, X): the centres of level `level`."""
    nx, ny, nz = config.grid_levels[level]
    r = config.point_cloud_range
    axes = [r[a] + (torch.arange(n, dtype=torch.float64) + 0.5) * ((r[a + 3] - r[a]) / n)
            for a, n in enumerate((nx, ny, nz))]
    z, y, x = torch.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    return x, y, z


def reference_points(config, level):
    """Returns: (points (N, 2) float32 [s_x, s_y], visible (N,) bool) in query order.

    s = ((theta + pi) / 2pi, (phi_max - phi) / (phi_max - phi_min)), s_x
    wrapped into [0, 1); visible iff 0 < s_x < 1 and 0 < s_y < 1 (upstream's
    strict test). With content_size and upstream_normalisation False, s is
    then scaled by content / input size so it lands on the content of a
    padded input; visibility is decided before that scaling.
    """
    x, y, z = voxel_centres(config, level)
    theta = torch.atan2(y, x)
    phi = torch.atan2(z, torch.hypot(x, y))
    s_x = torch.remainder((theta + math.pi) / (2 * math.pi), 1.0)
    s_y = (config.phi_max - phi) / (config.phi_max - config.phi_min)
    s = torch.stack([s_x, s_y], -1).reshape(-1, 2).to(torch.float32)
    s[:, 0] = torch.where(s[:, 0] >= 1, torch.zeros_like(s[:, 0]), s[:, 0])
    visible = (s[:, 0] > 0) & (s[:, 0] < 1) & (s[:, 1] > 0) & (s[:, 1] < 1)
    if config.content_size is not None and not config.upstream_normalisation:
        scale = torch.tensor([config.content_size[0] / config.image_width,
                              config.content_size[1] / config.image_height], dtype=torch.float64)
        s = (s.to(torch.float64) * scale).to(torch.float32)
    return s, visible


def descriptor_volume(config, level, kind):
    """Returns: the descriptor volume (C, X, Y, Z) float32 of level `level`.

    kind 'csrr' [x, y, sin, cos, z, rho], 'rtz' [rho, z, sin, cos], 'xyz'
    [x, y, z] (another kind raises ValueError); x, y, rho divided by the half extent in x, z mapped linearly
    from [z_min, z_max] to [-1, 1] (docs/spec.md §2). On the z axis sin = 0, cos = 1.
    """
    if kind not in ("csrr", "rtz", "xyz"):
        raise ValueError(f"descriptor_volume: kind '{kind}' is not csrr, rtz or xyz")
    x, y, z = voxel_centres(config, level)
    r = config.point_cloud_range
    half = 0.5 * (r[3] - r[0])
    rho = torch.hypot(x, y)
    axis = rho == 0
    safe = torch.where(axis, torch.ones_like(rho), rho)
    sin = torch.where(axis, torch.zeros_like(rho), y / safe)
    cos = torch.where(axis, torch.ones_like(rho), x / safe)
    zs = (z - 0.5 * (r[2] + r[5])) * (2.0 / (r[5] - r[2]))
    channels = {"csrr": [x / half, y / half, sin, cos, zs, rho / half],
                "rtz": [rho / half, zs, sin, cos],
                "xyz": [x / half, y / half, zs]}[kind]
    # (C, Z, Y, X) -> (C, X, Y, Z)
    return torch.stack(channels).permute(0, 3, 2, 1).contiguous().to(torch.float32)
