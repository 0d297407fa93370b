"""Shared by the reference tests: the import path, the seed, and a report of it on failure."""
import os
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "reference"))

SEED = int(os.environ.get("SPHEREOCC_TEST_SEED", "7"))


class TempDirCase(unittest.TestCase):
    """A test case with a fresh temporary directory, self.dir, per test."""

    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()


def main():
    """Runs the calling module's tests; prints the seed when one fails. Exits non-zero on failure."""
    import torch
    torch.set_num_threads(1)
    program = unittest.main(module="__main__", exit=False, verbosity=1)
    if not program.result.wasSuccessful():
        print(f"seed: {SEED} (set SPHEREOCC_TEST_SEED to change it)", file=sys.stderr)
        sys.exit(1)
