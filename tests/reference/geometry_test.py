"""Reference points, visibility and descriptors against a per-voxel evaluation with Python's math."""
import dataclasses
import math
import unittest

import numpy as np

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import geometry


def centre(c, level, i, j, k):
    r = c.point_cloud_range
    return [r[a] + (n + 0.5) * (r[a + 3] - r[a]) / c.grid_levels[level][a] for a, n in enumerate((i, j, k))]


def oracle(c, level):
    """Per voxel in (z, y, x) order: s (float64), visibility, csrr and rtz descriptors."""
    nx, ny, nz = c.grid_levels[level]
    r = c.point_cloud_range
    half = (r[3] - r[0]) / 2
    s, vis, csrr, rtz = [], [], [], []
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                x, y, z = centre(c, level, i, j, k)
                rho = math.sqrt(x * x + y * y)
                dist = math.sqrt(x * x + y * y + z * z)
                theta = math.atan2(y, x)
                if theta >= math.pi:
                    theta -= 2 * math.pi
                phi = math.asin(z / dist) if dist > 0 else 0.0
                sx = (theta + math.pi) / (2 * math.pi)
                sx = 0.0 if sx >= 1 else sx
                sy = (c.phi_max - phi) / (c.phi_max - c.phi_min)
                s.append((sx, sy))
                vis.append(0 < sx < 1 and 0 < sy < 1)
                sin, cos = (y / rho, x / rho) if rho > 0 else (0.0, 1.0)
                zs = 2 * (z - r[2]) / (r[5] - r[2]) - 1
                csrr.append((x / half, y / half, sin, cos, zs, rho / half))
                rtz.append((rho / half, zs, sin, cos))
    return np.array(s), np.array(vis), np.array(csrr), np.array(rtz)


class ReferencePoints(unittest.TestCase):
    def check(self, c, level):
        s, vis = geometry.reference_points(c, level)
        s_ref, vis_ref, csrr_ref, rtz_ref = oracle(c, level)
        np.testing.assert_allclose(s.numpy(), s_ref, rtol=0, atol=2e-7, err_msg=f"level {level}")
        np.testing.assert_array_equal(vis.numpy(), vis_ref, err_msg=f"level {level}")
        nx, ny, nz = c.grid_levels[level]
        for kind, ref in (("csrr", csrr_ref), ("rtz", rtz_ref)):
            volume = geometry.descriptor_volume(c, level, kind).numpy()
            self.assertEqual(volume.shape, (ref.shape[1], nx, ny, nz))
            # (C, X, Y, Z) -> (z, y, x) query order
            queries = volume.transpose(3, 2, 1, 0).reshape(-1, ref.shape[1])
            np.testing.assert_allclose(queries, ref, rtol=0, atol=3e-7, err_msg=f"{kind} level {level}")
        xyz = geometry.descriptor_volume(c, level, "xyz").numpy().transpose(3, 2, 1, 0).reshape(-1, 3)
        np.testing.assert_allclose(xyz, csrr_ref[:, [0, 1, 4]], rtol=0, atol=3e-7)

    def test_tiny_levels(self):
        c = cfg.tiny()
        for level in range(3):
            self.check(c, level)

    def test_full_levels(self):
        c = cfg.baseline()
        for level in range(3):
            self.check(c, level)

    def test_both_visibilities_occur(self):
        c = cfg.tiny()
        for level in range(3):
            vis = geometry.reference_points(c, level)[1]
            self.assertTrue(bool(vis.any()) and not bool(vis.all()), f"level {level}")

    def test_negative_x_axis_wraps_to_zero(self):
        # Level 2 of tiny is 5 x 5 x 1: voxel (0, 2, 0) lies on y = 0, x < 0, where theta = +pi -> -pi.
        c = cfg.tiny()
        s, vis = geometry.reference_points(c, 2)
        n = (0 * 5 + 2) * 5 + 0
        self.assertEqual(centre(c, 2, 0, 2, 0)[1], 0.0)
        self.assertEqual(float(s[n, 0]), 0.0)
        self.assertFalse(bool(vis[n]))

    def test_vertical_axis(self):
        # Voxel (2, 2, 0) of tiny level 2 is on the z axis: theta = 0, sin = 0, cos = 1, phi = -pi/2.
        c = cfg.tiny()
        s, vis = geometry.reference_points(c, 2)
        n = (0 * 5 + 2) * 5 + 2
        self.assertEqual(float(s[n, 0]), 0.5)
        self.assertGreater(float(s[n, 1]), 1.0)
        self.assertFalse(bool(vis[n]))
        rtz = geometry.descriptor_volume(c, 2, "rtz")
        self.assertEqual(rtz[:, 2, 2, 0].tolist(), [0.0, rtz[1, 2, 2, 0].item(), 0.0, 1.0])

    def test_unknown_descriptor(self):
        with self.assertRaises(ValueError):
            geometry.descriptor_volume(cfg.tiny(), 0, "polar")

    def test_content_size_scaling(self):
        c = dataclasses.replace(cfg.tiny(), content_size=(192, 48), upstream_normalisation=False)
        s, vis = geometry.reference_points(c, 0)
        s_ref, vis_ref, _, _ = oracle(c, 0)
        np.testing.assert_allclose(s.numpy(), s_ref * [192 / 256, 48 / 64], rtol=0, atol=2e-7)
        np.testing.assert_array_equal(vis.numpy(), vis_ref)
        upstream = dataclasses.replace(c, upstream_normalisation=True)
        np.testing.assert_allclose(geometry.reference_points(upstream, 0)[0].numpy(), s_ref, rtol=0, atol=2e-7)


if __name__ == "__main__":
    support.main()
