"""Checks the README's quick start (examples/outside/find_package/quickstart.cpp):
usage: quickstart_check.py QUICKSTART.

Every printed pixel is recomputed in float64 numpy from paper eq. 2 (within
the float path's 2e-3 px bound, 1e-4 for the double one), its in-view flag
from the vertical field of view, and the voxel from floor((c - min) / 0.5).
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402

check = CHECKS.check
W, H, PHI_MIN, PHI_MAX = 2496, 512, -0.815, math.pi / 2


def main():
    out = CHECKS.run().stdout
    print(out)
    for (x, y, z), tol in (((10, 2, -1), 1e-4), ((10, 2, -1), 2e-3), ((-5, 5, 0), 2e-3), ((1, 0, -5), 2e-3)):
        u = (math.atan2(y, x) + math.pi) / (2 * math.pi) * W
        v = (PHI_MAX - math.atan2(z, math.hypot(x, y))) / (PHI_MAX - PHI_MIN) * H
        seen = "in view" if 0 <= v < H else "out of view"
        lines = re.findall(rf"\({x}, {y}, {z}\) m: pixel \((\S+), (\S+)\), ({seen})\n", out)
        check(any(abs(float(a) - u) <= tol and abs(float(b) - v) <= tol for a, b, _ in lines),
              f"({x}, {y}, {z}): numpy has ({u:.4f}, {v:.4f}), {seen}")
    voxel = tuple(math.floor((c - lo) / 0.5) for c, lo in zip((10, 2, -1), (-50, -50, -5)))
    check(f"(10, 2, -1) m: voxel {voxel}\n".replace(",)", ")") in out, f"numpy's voxel is {voxel}")
    CHECKS.finish()


if __name__ == "__main__":
    main()
