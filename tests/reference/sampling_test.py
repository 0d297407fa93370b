"""deformable_sample against a direct bilinear evaluation (zeros) and an explicitly tiled map (wrap_x)."""
import unittest

import numpy as np
import torch

import support
from sphereocc_ref.sampling import deformable_sample


def bilinear_zeros(plane, px, py):
    """mmcv/grid_sample semantics on pixel coordinates: taps outside the plane read 0."""
    h, w = plane.shape
    if not (np.isfinite(px) and np.isfinite(py)):
        return 0.0
    x0, y0 = int(np.floor(px)), int(np.floor(py))
    fx, fy = px - x0, py - y0
    total = 0.0
    for dy, wy in ((0, 1 - fy), (1, fy)):
        for dx, wx in ((0, 1 - fx), (1, fx)):
            yy, xx = y0 + dy, x0 + dx
            if 0 <= yy < h and 0 <= xx < w:
                total += wy * wx * plane[yy, xx]
    return total


def direct(value, h, w, loc, weights, tiles=1):
    """Per query, head and point, in float64. tiles = 3 samples a [V V V] map at x + W (wrap_x)."""
    n, heads, points, _ = loc.shape
    hd = value.shape[1] // heads
    maps = value.T.reshape(heads, hd, h, w).astype(np.float64)
    if tiles == 3:
        maps = np.concatenate([maps, maps, maps], axis=-1)
    out = np.zeros((n, heads * hd))
    for q in range(n):
        for m in range(heads):
            for p in range(points):
                px = loc[q, m, p, 0] * w - 0.5 + (w if tiles == 3 else 0)
                py = loc[q, m, p, 1] * h - 0.5
                for c in range(hd):
                    out[q, m * hd + c] += weights[q, m, p] * bilinear_zeros(maps[m, c], px, py)
    return out


class DeformableSample(unittest.TestCase):
    def draw(self, rng, n=40, heads=4, points=3, hd=2, h=5, w=7, spread=0.6):
        value = rng.standard_normal((h * w, heads * hd)).astype(np.float32)
        loc = rng.uniform(0.5 - spread, 0.5 + spread, (n, heads, points, 2)).astype(np.float32)
        weights = rng.uniform(0, 1, (n, heads, points)).astype(np.float32)
        return value, h, w, loc, weights

    def run_sampler(self, value, h, w, loc, weights, padding):
        return deformable_sample(torch.from_numpy(value), h, w, torch.from_numpy(loc), torch.from_numpy(weights),
                                 padding).numpy()

    def test_zeros_matches_direct_bilinear(self):
        rng = np.random.default_rng(support.SEED)
        args = self.draw(rng, spread=0.7)  # many taps fall outside the map
        np.testing.assert_allclose(self.run_sampler(*args, "zeros"), direct(*args), rtol=1e-5, atol=1e-5)

    def test_wrap_x_matches_tiled_map(self):
        rng = np.random.default_rng(support.SEED + 1)
        args = self.draw(rng, spread=1.4)  # s_x in [-0.9, 1.9]: wraps both ways
        got = self.run_sampler(*args, "wrap_x")
        np.testing.assert_allclose(got, direct(*args, tiles=3), rtol=1e-5, atol=1e-5)
        self.assertGreater(np.abs(got - direct(*args)).max(), 0.1)  # it really differs from zeros

    def test_wrap_x_at_the_seam(self):
        # s_x = 0 and s_x = 1 are the same column boundary; exact integers of W wrap to the same value.
        rng = np.random.default_rng(support.SEED + 2)
        value, h, w, _, _ = self.draw(rng)
        loc = np.array([[[[0.0, 0.5]]], [[[1.0, 0.5]]], [[[-1.0, 0.5]]], [[[2.0, 0.5]]]], dtype=np.float32)
        loc = np.repeat(np.repeat(loc, 4, 1), 1, 2)
        weights = np.ones((4, 4, 1), dtype=np.float32)
        got = self.run_sampler(value, h, w, loc, weights, "wrap_x")
        for q in range(1, 4):
            np.testing.assert_allclose(got[q], got[0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(got[:2], direct(value, h, w, loc[:2], weights[:2], tiles=3), rtol=1e-5, atol=1e-5)

    def test_non_finite_locations_give_nan_for_their_query_only(self):
        rng = np.random.default_rng(support.SEED + 3)
        value, h, w, loc, weights = self.draw(rng, n=4, points=1)
        loc[0, :, :, 0] = np.nan
        loc[1, :, :, 1] = np.inf
        loc[2, :, :, 0] = -np.inf
        for padding in ("zeros", "wrap_x"):
            got = self.run_sampler(value, h, w, loc, weights, padding)
            self.assertTrue(np.isnan(got[:3]).all(), padding)
            np.testing.assert_allclose(got[3], direct(value, h, w, loc[3:], weights[3:], tiles=3 if padding == "wrap_x" else 1)[0], rtol=1e-5, atol=1e-5)

    def test_no_queries(self):
        rng = np.random.default_rng(support.SEED + 4)
        value, h, w, loc, weights = self.draw(rng, n=0)
        for padding in ("zeros", "wrap_x"):
            self.assertEqual(self.run_sampler(value, h, w, loc, weights, padding).shape, (0, 8))

    def test_bad_arguments(self):
        rng = np.random.default_rng(support.SEED + 5)
        value, h, w, loc, weights = self.draw(rng)
        with self.assertRaises(ValueError):
            self.run_sampler(value, h, w + 1, loc, weights, "zeros")
        with self.assertRaises(ValueError):
            self.run_sampler(value, h, w, loc, weights[:, :, :2], "zeros")
        with self.assertRaises(ValueError):
            self.run_sampler(value, h, w, loc, weights, "border")


if __name__ == "__main__":
    support.main()
