"""Checks that the README quotes example files verbatim: usage:
readme_quotes_test.py README.md PATH...

A code block the README quotes is introduced by a line `<!-- PATH -->`
(PATH relative to the README's folder) directly above its opening fence; its
text must equal the file's. Every PATH given on the command line must be
quoted, so the check cannot pass by finding no quotes. Exits 1 on failure.
"""
import os
import re
import sys


def quotes(text):
    """Returns {path: block text} of every quoted block."""
    found = {}
    for m in re.finditer(r"^<!-- (\S+) -->\n```[a-z]*\n(.*?)^```$", text, flags=re.MULTILINE | re.DOTALL):
        found[m.group(1)] = m.group(2)
    return found


def main():
    readme, required = sys.argv[1], sys.argv[2:]
    root = os.path.dirname(os.path.abspath(readme))
    with open(readme, encoding="utf-8") as f:
        found = quotes(f.read())
    failures = [f"{p} is not quoted" for p in required if p not in found]
    for path, block in found.items():
        with open(os.path.join(root, path), encoding="utf-8") as f:
            if f.read() != block:
                failures.append(f"the block quoting {path} differs from the file")
    for path in found:
        print(f"quoted verbatim: {path}" if not any(path in x for x in failures) else f"FAILED: {path}")
    for failure in failures:
        print("FAILED:", failure)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
