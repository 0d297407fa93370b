"""What the examples' checkers share: the repository's oracles (tools/) on
the import path, and apps/cli_checks.py's Checks of the example program
named on the command line (CHECKS.run runs it with its exit code checked)."""
import os
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, os.path.join(ROOT, "apps"))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import cli_checks  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
