"""Checks that every include under include/sphereocc/ points down the layers
of docs/architecture.md: an area includes its own headers and those of areas
in lower layers only; umbrella headers include their own area's headers.
The checker is first run on small trees made here, so a checker that accepts
everything fails too."""
import pathlib
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]sphereocc/([^>"]+)[>"]', re.M)
ROW = re.compile(r"^\|\s*(\d+)\s*\|\s*([a-z_]+)\s*\|", re.M)


def layers_of(architecture_md):
    """Returns {area: layer} from the layers table."""
    return {area: int(layer) for layer, area in ROW.findall(architecture_md)}


def area_of(relative):
    """The area of a path relative to include/sphereocc/: its first folder, or
    for an umbrella `<area>.hpp` that area (sphereocc.hpp: None, it may include all)."""
    parts = pathlib.PurePosixPath(relative).parts
    if len(parts) > 1:
        return parts[0]
    stem = pathlib.PurePosixPath(relative).stem
    return None if stem == "sphereocc" else stem


def violations(include_root, layers):
    """Returns a list of "file: problem" strings for include_root/sphereocc."""
    root = pathlib.Path(include_root) / "sphereocc"
    found = []
    for path in sorted(root.rglob("*.hpp")):
        relative = path.relative_to(root).as_posix()
        area = area_of(relative)
        if area is None:
            continue
        if area not in layers:
            found.append(f"{relative}: area '{area}' is not in the layers table")
            continue
        for target in INCLUDE.findall(path.read_text(encoding="utf-8")):
            to = area_of(target)
            if to is None:
                found.append(f"{relative}: includes the umbrella sphereocc.hpp")
            elif to == area:
                continue
            elif to not in layers:
                found.append(f"{relative}: includes {target} of unlisted area '{to}'")
            elif layers[to] >= layers[area]:
                found.append(f"{relative}: includes {target} (layer {layers[to]} is not below "
                             f"{area}'s layer {layers[area]})")
    return found


def write_tree(root, files):
    for name, text in files.items():
        path = pathlib.Path(root) / "sphereocc" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def self_test():
    layers = {"detail": 0, "geometry": 1, "io": 1, "grid": 2}
    cases = [
        ({"grid/a.hpp": '#include "sphereocc/geometry/b.hpp"\n#include <sphereocc/detail/c.hpp>\n'}, 0),
        ({"grid.hpp": '#include "sphereocc/grid/a.hpp"\n'}, 0),
        ({"geometry/b.hpp": '#include "sphereocc/grid/a.hpp"\n'}, 1),      # upward
        ({"geometry/b.hpp": '  #  include "sphereocc/io/x.hpp"\n'}, 1),    # sideways
        ({"detail/c.hpp": '#include "sphereocc/io/detail/x.hpp"\n'}, 1),   # detail is the bottom
        ({"viz/d.hpp": "\n"}, 1),                                           # unlisted area
        ({"grid/a.hpp": '#include "sphereocc/sphereocc.hpp"\n'}, 1),
    ]
    for files, expected in cases:
        with tempfile.TemporaryDirectory() as root:
            write_tree(root, files)
            got = violations(root, layers)
            assert len(got) == expected, (files, got)


def main():
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parents[2])
    self_test()
    layers = layers_of((repo / "docs" / "architecture.md").read_text(encoding="utf-8"))
    assert layers.get("detail") == 0, "docs/architecture.md: no layers table with detail at layer 0"
    found = violations(repo / "include", layers)
    for problem in found:
        print(problem)
    print(f"layering: {len(layers)} areas, {len(found)} violations")
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()
