"""Checks that the repository explains itself: every citation of the
contract points into docs/spec.md at a section it has, every docs/*.md that a
file names exists, and nothing refers to documents or trackers outside the
repository (a SPEC file, ../shared, issue numbers). Runs first on made-up
texts, so a checker that accepts everything fails too."""
import pathlib
import re
import subprocess
import sys

SECTION = re.compile(r"^## (\d+)\.", re.M)
SPEC_CITATION = re.compile(r"docs/spec\.md §\s?(\d+)(?:\s?[–-]\s?§?(\d+))?")
DOC = re.compile(r"\bdocs/([A-Za-z0-9_]+\.md)")
OUTSIDE = [
    (re.compile(r"\bSPEC\b"), "cites SPEC; the contract is docs/spec.md"),
    (re.compile(r"\.\./shared\b"), "points outside the repository (../shared)"),
    (re.compile(r"\b(?:issues?|issue's)\b", re.I), "mentions an issue; say what is required, as the project"),
]
SKIPPED = ("fuzz/corpus/", "tests/architecture/citations_test.py")
SKIPPED_SUFFIXES = (".png", ".npy", ".npz", ".safetensors", ".bin", ".gz", ".label")


# The one reference outside that is allowed: the default of the CMake
# variable naming the paper's LaTeX source, which is not in the repository
# (tests/CMakeLists.txt; the taxonomy tests skip their paper checks without it).
PAPER_DEFAULT = "set(SPHEREOCC_PAPER "


def problems_of(name, text, sections, docs):
    found = []
    lines = text.split("\n")
    for pattern, problem in OUTSIDE:
        for m in pattern.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            if lines[line - 1].lstrip().startswith(PAPER_DEFAULT):
                continue
            found.append(f"{name}:{line}: {problem}")
    for m in SPEC_CITATION.finditer(text):
        for n in filter(None, m.groups()):
            if int(n) not in sections:
                line = text.count("\n", 0, m.start()) + 1
                found.append(f"{name}:{line}: docs/spec.md has no section {n}")
    for m in DOC.finditer(text):
        if m.group(1) not in docs:
            line = text.count("\n", 0, m.start()) + 1
            found.append(f"{name}:{line}: docs/{m.group(1)} does not exist")
    return found


def self_test():
    sections, docs = {1, 2}, {"spec.md", "grid.md"}
    cases = [
        ("see docs/spec.md §1 and docs/spec.md §1–2, docs/grid.md", 0),
        ("frames as in SPEC §1", 1),
        ("docs/spec.md §9", 1),
        ("docs/spec.md §1–3", 1),
        ("docs/nothing.md", 1),
        ("as the Issue asks", 1),
        ("see ../shared/SPEC.md", 2),
        ("misspecified tissue", 0),
        ('set(SPHEREOCC_PAPER "${X}/../shared/p.tex" CACHE FILEPATH', 0),
        ('set(OTHER "${X}/../shared/p.tex")', 1),
    ]
    for text, expected in cases:
        got = problems_of("t", text, sections, docs)
        assert len(got) == expected, (text, got)


def main():
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parents[2])
    self_test()
    spec = (repo / "docs" / "spec.md").read_text(encoding="utf-8")
    sections = {int(n) for n in SECTION.findall(spec)}
    docs = {p.name for p in (repo / "docs").glob("*.md")}
    files = subprocess.run(["git", "-C", str(repo), "ls-files", "--cached", "--others", "--exclude-standard"],
                           check=True, capture_output=True, text=True).stdout.split()
    found = []
    for name in files:
        if name.startswith(SKIPPED) or name.endswith(SKIPPED_SUFFIXES) or not (repo / name).is_file():
            continue
        try:
            text = (repo / name).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        found += problems_of(name, text, sections, docs)
    for problem in found:
        print(problem)
    print(f"citations: {len(files)} files, spec sections {sorted(sections)}, {len(found)} problems")
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()
