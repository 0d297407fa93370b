"""What the command-line programs' end-to-end tests share: checks that
collect failures instead of stopping at the first, running the program with
its exit code and stderr checked, --help and --version, and the exit status
of the test.

Run as a script, `cli_checks.py --public-api APPS_DIR` checks that the
programs use the library's public API only: it fails on any source under
APPS_DIR that includes a header under a detail/ directory or names a
detail:: namespace."""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def project_version():
    """The version the top-level CMakeLists.txt declares."""
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        return re.search(r"project\(sphereocc VERSION ([0-9.]+)", f.read()).group(1)


class Checks:
    def __init__(self, program):
        self.program = program
        self.failures = []

    def check(self, condition, what):
        if not condition:
            self.failures.append(what)
            print("FAILED:", what)

    def run(self, *args, code=0, contains=None):
        """Runs the program; checks its exit code and, if given, a fragment of its stderr."""
        r = subprocess.run([self.program, *args], capture_output=True, text=True)
        self.check(r.returncode == code, f"exit code {r.returncode}, expected {code}: {args}\n{r.stdout}\n{r.stderr}")
        if contains is not None:
            self.check(contains in r.stderr, f"stderr lacks {contains!r}: {r.stderr}")
        return r

    def help_and_version(self, *command, options=()):
        """--help and --version, after the subcommand `command` if given,
        exit 0 and print on stdout: the help starts with the usage line and
        describes each of `options`; the version is the project's."""
        name = os.path.basename(self.program)
        for flag in ("--help", "-h"):
            r = self.run(*command, flag)
            self.check(r.stdout.startswith(f"usage: {name}"), f"{command} {flag} prints no usage: {r.stdout}")
            for option in ("--version", *options):
                self.check(f"\n  {option}" in r.stdout, f"{command} {flag} does not describe {option}: {r.stdout}")
        r = self.run(*command, "--version")
        self.check(r.stdout == f"{name} (sphereocc) {project_version()}\n", f"--version prints {r.stdout!r}")

    def finish(self):
        """Exits 1 after printing the count when a check failed, else says so and returns."""
        if self.failures:
            print(f"{len(self.failures)} failures")
            sys.exit(1)
        print("all checks passed")


def private_uses(apps_dir):
    """(file, line number, line) of every include of a detail/ header and
    every detail:: name in the sources under apps_dir."""
    found = []
    for dirpath, _, names in os.walk(apps_dir):
        for name in sorted(names):
            if not name.endswith((".cpp", ".hpp")):
                continue
            path = os.path.join(dirpath, name)
            with open(path) as f:
                for n, line in enumerate(f, 1):
                    if re.match(r"\s*#\s*include\s*[<\"].*\bdetail/", line) or re.search(r"\bdetail::", line):
                        found.append((path, n, line.strip()))
    return found


if __name__ == "__main__" and sys.argv[1:2] == ["--public-api"]:
    uses = private_uses(sys.argv[2])
    for path, n, line in uses:
        print(f"{path}:{n}: the programs use the public API only, not: {line}")
    # The check itself: it finds what it must refuse.
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, "probe.cpp"), "w") as f:
            f.write('#include <sphereocc/detail/json.hpp>\n#include "sphereocc/io/npy.hpp"\n'
                    "int x = sphereocc::detail::y;\n")
        probe = [n for _, n, _ in private_uses(tmp)]
        if probe != [1, 3]:
            print(f"the check misses private uses: found lines {probe} of the probe, expected [1, 3]")
            sys.exit(1)
    sys.exit(1 if uses else 0)
