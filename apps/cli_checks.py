"""What the command-line programs' end-to-end tests share: checks that
collect failures instead of stopping at the first, running the program with
its exit code and stderr checked, and the exit status of the test."""
import subprocess
import sys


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

    def finish(self):
        """Exits 1 after printing the count when a check failed, else says so and returns."""
        if self.failures:
            print(f"{len(self.failures)} failures")
            sys.exit(1)
        print("all checks passed")
