#!/usr/bin/env python3
"""Checks that CMake states lidarpr's layering: every #include of another module's header
is covered by a declared edge (target_link_libraries of lidarpr::<module>, or of
lidarpr::<module>_headers, its header-only part: config structs, name tables, version
shims), every declared edge is used, the graph has no cycle, and the edge list in docs/architecture.md (between the
markers <!-- module-edges --> and <!-- /module-edges -->) is the build's own.

    python3 scripts/check_layering.py            # check; exit 1 naming each problem
    python3 scripts/check_layering.py --print    # the edge list, as the doc holds it

Standard library only (any python3).
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
DOC = ROOT / "docs" / "architecture.md"
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"', re.MULTILINE)
LINKED = re.compile(r"lidarpr::([a-z_]+)")
ALIAS = re.compile(r"add_library\(lidarpr::([a-z_]+)\s+ALIAS")


def modules():
    return sorted(p.name for p in SRC.iterdir()
                  if (p / "CMakeLists.txt").is_file() and p.name != "apps")


def declared_edges(module, known):
    """Module -> set of (module it may include, via settings only?)."""
    text = (SRC / module / "CMakeLists.txt").read_text()
    text = "\n".join(line.split("#", 1)[0] for line in text.splitlines())  # comments out
    own = set(ALIAS.findall(text))
    edges = {}
    for name in LINKED.findall(text):
        if name in own:
            continue
        target = name[: -len("_headers")] if name.endswith("_headers") else name
        if target not in known or target == module:
            continue
        # A full link covers everything; a headers link only its header-only part.
        edges[target] = edges.get(target, True) and name.endswith("_headers")
    return edges


def included(module, known):
    """Module -> {other module: [files of `module` that include it]}."""
    found = {}
    for path in sorted((SRC / module).rglob("*")):
        if path.suffix not in (".h", ".cpp", ".in"):
            continue
        for other in INCLUDE.findall(path.read_text(errors="replace")):
            if other in known and other != module:
                found.setdefault(other, []).append(str(path.relative_to(SRC)))
    return found


def edge_lines(edges):
    lines = []
    for module in sorted(edges):
        items = [f"{t} (headers)" if headers_only else t
                 for t, headers_only in sorted(edges[module].items())]
        lines.append(f"{module}: {', '.join(items) if items else '-'}")
    return lines


def find_cycle(edges):
    state = {}

    def visit(node, path):
        state[node] = 1
        for nxt in edges.get(node, {}):
            if state.get(nxt) == 1:
                return path + [node, nxt]
            if state.get(nxt) is None:
                cycle = visit(nxt, path + [node])
                if cycle:
                    return cycle
        state[node] = 2
        return None

    for node in edges:
        if state.get(node) is None:
            cycle = visit(node, [])
            if cycle:
                return cycle
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--print", action="store_true", help="print the edge list and exit")
    args = parser.parse_args()
    known = set(modules())
    edges = {m: declared_edges(m, known) for m in known}
    if args.print:
        print("\n".join(edge_lines(edges)))
        return 0
    problems = []
    for module in sorted(known):
        uses = included(module, known)
        for other, files in sorted(uses.items()):
            if other not in edges[module]:
                problems.append(f"{module} includes {other} ({', '.join(files[:3])}) but "
                                f"src/{module}/CMakeLists.txt links neither lidarpr::{other} "
                                f"nor lidarpr::{other}_headers")
        for other in sorted(edges[module]):
            if other not in uses:
                problems.append(f"src/{module}/CMakeLists.txt links lidarpr::{other} but no "
                                f"file of {module} includes a header of {other}: remove it")
    cycle = find_cycle(edges)
    if cycle:
        problems.append("the module graph has a cycle: " + " -> ".join(cycle))
    doc = DOC.read_text()
    match = re.search(r"<!-- module-edges -->\n```\n(.*?)```\n<!-- /module-edges -->", doc,
                      re.DOTALL)
    if not match:
        problems.append(f"{DOC.relative_to(ROOT)} has no <!-- module-edges --> block")
    elif match.group(1).strip().splitlines() != edge_lines(edges):
        problems.append(f"{DOC.relative_to(ROOT)}: the module-edges block is not the build's "
                        "graph; replace it with the output of "
                        "`python3 scripts/check_layering.py --print`")
    for problem in problems:
        print(f"check_layering: {problem}", file=sys.stderr)
    if not problems:
        print(f"check_layering: {len(known)} modules, "
              f"{sum(len(e) for e in edges.values())} declared edges, all used, "
              "every cross-module include declared, no cycle, docs/architecture.md agrees")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
