#!/usr/bin/env python3
"""Checks that CMake states lidarpr's layering and that docs/architecture.md draws it.

The build: every #include of another module's header is covered by a declared edge
(target_link_libraries of lidarpr::<module>, or of lidarpr::<module>_headers, its header-only
part: config structs, name tables, version shims), every declared edge is used, and the graph
has no cycle. The doc, against the modules of src/ (each folder with a CMakeLists.txt) and
those edges:
- the module table (the one headed "| module | job |") has one row per module, none other;
- the diagram (between <!-- module-diagram --> and <!-- /module-diagram -->) draws every
  module, apps/lidarpr on top, each on its row: one above the highest module it links
  (core, linking none, on row 0), so that every edge points down;
- the edge list (between <!-- module-edges --> and <!-- /module-edges -->) states each
  module's edges as the build declares them, no more, no fewer.
And config, which binds YAML to every module's config structs: the headers it reaches
(its includes, transitively) are, beyond core and its own, only the modules' header-only
config parts (CONFIG_MAY_REACH), never a module's functions or aggregate headers.

    python3 scripts/check_layering.py           # check; exit 1 naming each problem
    python3 scripts/check_layering.py --print   # the diagram and the edge list, as the doc holds them
    python3 scripts/check_layering.py --fix     # write both into docs/architecture.md

Standard library only (any python3).
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
DOC = ROOT / "docs" / "architecture.md"
DOC_NAME = "docs/architecture.md"
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"', re.MULTILINE)
LINKED = re.compile(r"lidarpr::([a-z_]+)")
ALIAS = re.compile(r"add_library\(lidarpr::([a-z_]+)\s+ALIAS")
APP = "apps/lidarpr"  # the executable, drawn on top of the diagram
TABLE_HEADER = re.compile(r"^\| module \| job \|", re.MULTILINE)
# What config may reach of other modules: their config structs (*_config.h, *_settings.h),
# the enums they name (*_kind.h) and these name tables and plain types, all header-only.
CONFIG_MAY_REACH = re.compile(r"^[a-z_]+/[a-z_]+_(config|settings|kind)\.h$")
CONFIG_MAY_ALSO_REACH = {
    "bank/fusion.h",            # ensemble fusion names
    "data/revisit_criteria.h",  # dataset.ground_truth's struct
    "data/scan.h",              # Point and Scan, through projection/types.h
    "data/sensor_model.h",      # the sensor presets' names (inline)
    "distributed/backend.h",    # train.distributed.backend's enum and names
    "projection/types.h",       # projection kinds and their names
}
INCLUDE_PATH = re.compile(r'^\s*#\s*include\s+"([a-z_]+/[^"]+)"', re.MULTILINE)


def modules():
    return sorted(p.name for p in SRC.iterdir()
                  if (p / "CMakeLists.txt").is_file() and p.name != "apps")


def declared_edges(module, known):
    """{module that `module` (a folder of src/) links: True when only its headers part}."""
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


def rows_of(edges, app_links):
    """{module: its row}: 0 for a module that links none, else one above the highest module it
    links; the executable one above the highest of its links."""
    rows = {}

    def row(module):
        if module not in rows:
            rows[module] = 1 + max((row(m) for m in edges[module]), default=-1)
        return rows[module]

    for module in edges:
        row(module)
    rows[APP] = 1 + max((rows[m] for m in app_links), default=-1)
    return rows


def diagram_lines(rows):
    """One line per row, top row first: `N  module  module ...`."""
    width = len(str(max(rows.values())))
    return [f"{n:>{width}}  " + "  ".join(sorted(m for m in rows if rows[m] == n))
            for n in range(max(rows.values()), -1, -1)]


def block(doc, name):
    """The lines of the code block between <!-- name --> and <!-- /name -->, or None."""
    match = re.search(rf"<!-- {name} -->\n```\n(.*?)```\n<!-- /{name} -->", doc, re.DOTALL)
    return None if match is None else match.group(1).strip("\n").splitlines()


def replace_block(doc, name, lines):
    return re.sub(rf"(<!-- {name} -->\n```\n).*?(```\n<!-- /{name} -->)",
                  lambda m: m.group(1) + "\n".join(lines) + "\n" + m.group(2), doc,
                  flags=re.DOTALL)


def table_modules(doc):
    """The first cells of the module table's rows, in order; None without the table."""
    match = TABLE_HEADER.search(doc)
    if match is None:
        return None
    names = []
    for line in doc[match.start():].splitlines()[2:]:  # past the header and |---|
        if not line.startswith("|"):
            break
        names.append(line.split("|")[1].strip().strip("`"))
    return names


def check_table(doc, known):
    names = table_modules(doc)
    if names is None:
        return [f"{DOC_NAME} has no module table (a table headed '| module | job | ...')"]
    problems = []
    for module in sorted(known):
        if names.count(module) == 0:
            problems.append(f"{DOC_NAME}: module {module} (src/{module}) has no row in the "
                            "module table: add one saying its job and the third-party code "
                            "it sees")
        elif names.count(module) > 1:
            problems.append(f"{DOC_NAME}: module {module} has {names.count(module)} rows in "
                            "the module table")
    for name in sorted(set(names) - set(known)):
        problems.append(f"{DOC_NAME}: the module table has a row for '{name}', which is not "
                        f"a module of src/ (no src/{name}/CMakeLists.txt)")
    return problems


def check_diagram(doc, rows, links):
    """`links`: {module or APP: what it links}."""
    lines = block(doc, "module-diagram")
    if lines is None:
        return [f"{DOC_NAME} has no <!-- module-diagram --> block"]
    drawn, problems = {}, []
    for line in lines:
        fields = line.split()
        if not fields or not fields[0].isdigit():
            problems.append(f"{DOC_NAME}: the diagram's line '{line}' is not 'ROW  MODULE ...'")
            continue
        for name in fields[1:]:
            drawn.setdefault(name, []).append(int(fields[0]))
    # {module drawn on a wrong row: by how many rows}
    moved = {m: drawn[m][0] - rows[m] for m in rows
             if len(drawn.get(m, [])) == 1 and drawn[m][0] != rows[m]}
    for module in sorted(rows, key=lambda m: (rows[m], m)):
        if module not in drawn:
            problems.append(f"{DOC_NAME}: module {module} is missing from the diagram; the "
                            f"build puts it on row {rows[module]}")
        elif len(drawn[module]) > 1:
            problems.append(f"{DOC_NAME}: the diagram draws {module} {len(drawn[module])} times")
        elif module in moved and not any(moved.get(m) == moved[module] for m in links[module]):
            # A module off by as many rows as one it links moved with it: named with that one.
            highest = sorted(m for m in links[module] if rows[m] == rows[module] - 1)
            why = (f"one above {', '.join(highest)}, the highest it links" if highest
                   else "it links no module")
            above = sorted(m for m in moved if m != module and moved[m] == moved[module]
                           and reaches(links, m, module))
            verb = "moves" if len(above) == 1 else "move"
            problems.append(f"{DOC_NAME}: the diagram draws {module} on row "
                            f"{drawn[module][0]}, the build puts it on row {rows[module]} "
                            f"({why})" + (f"; {', '.join(above)} {verb} with it" if above else ""))
    for name in sorted(set(drawn) - set(rows)):
        problems.append(f"{DOC_NAME}: the diagram draws '{name}', which is not a module of src/")
    if not problems and lines != diagram_lines(rows):
        problems.append(f"{DOC_NAME}: the diagram holds the right rows but not in the printed "
                        "form (top row first, modules sorted, two spaces apart)")
    return problems


def reaches(links, start, target):
    """Whether `start` links `target`, directly or through other modules."""
    pending, seen = [start], set()
    while pending:
        node = pending.pop()
        for nxt in links.get(node, ()):
            if nxt == target:
                return True
            if nxt not in seen:
                seen.add(nxt)
                pending.append(nxt)
    return False


def check_edge_list(doc, edges):
    lines = block(doc, "module-edges")
    if lines is None:
        return [f"{DOC_NAME} has no <!-- module-edges --> block"]
    stated, problems = {}, []
    for line in lines:
        module, colon, rest = line.partition(":")
        if not colon:
            problems.append(f"{DOC_NAME}: the edge list's line '{line}' is not 'MODULE: EDGES'")
            continue
        items = [] if rest.strip() == "-" else [i.strip() for i in rest.split(",")]
        stated[module.strip()] = {i.removesuffix(" (headers)"): i.endswith(" (headers)")
                                  for i in items}
    for module in sorted(edges):
        if module not in stated:
            problems.append(f"{DOC_NAME}: the edge list has no line for module {module}")
            continue
        doc_edges, build = stated[module], edges[module]
        for other in sorted(set(doc_edges) - set(build)):
            problems.append(f"{DOC_NAME}: the edge list states {module} -> {other}, which "
                            f"src/{module}/CMakeLists.txt does not link")
        for other in sorted(set(build) - set(doc_edges)):
            kind = f"lidarpr::{other}_headers" if build[other] else f"lidarpr::{other}"
            problems.append(f"{DOC_NAME}: src/{module}/CMakeLists.txt links {kind}, which the "
                            f"edge list does not state for {module}")
        for other in sorted(set(build) & set(doc_edges)):
            if build[other] != doc_edges[other]:
                said = "only the headers of" if doc_edges[other] else "all of"
                does = "only its headers part" if build[other] else "the library"
                problems.append(f"{DOC_NAME}: the edge list says {module} links {said} "
                                f"{other}; src/{module}/CMakeLists.txt links {does}")
    for name in sorted(set(stated) - set(edges)):
        problems.append(f"{DOC_NAME}: the edge list has a line for '{name}', which is not a "
                        "module of src/")
    if not problems and lines != edge_lines(edges):
        problems.append(f"{DOC_NAME}: the edge list holds the right edges but not in the "
                        "printed form (modules and their edges sorted)")
    return problems


def check_build(known, edges):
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
    return problems


def check_config_reach():
    """Headers of other modules that config reaches beyond CONFIG_MAY_REACH, with the path."""
    pending = [(m, f"src/{p.relative_to(SRC)}") for p in sorted((SRC / "config").rglob("*"))
               if p.suffix in (".h", ".cpp") for m in INCLUDE_PATH.findall(p.read_text())]
    reached = {}
    while pending:
        header, via = pending.pop()
        if header in reached or not (SRC / header).is_file():
            continue
        reached[header] = via
        pending += [(m, header) for m in INCLUDE_PATH.findall((SRC / header).read_text())]
    return [f"config reaches {header} (included by {via}): config binds YAML to the modules' "
            "config structs; include the module's *_config.h (move the struct there) or "
            "forward-declare, or state it in CONFIG_MAY_ALSO_REACH (scripts/check_layering.py) "
            "when it is header-only names"
            for header, via in sorted(reached.items())
            if not header.startswith(("config/", "core/")) and not CONFIG_MAY_REACH.match(header)
            and header not in CONFIG_MAY_ALSO_REACH]


def fix_doc(rows, edges, known):
    """Writes the diagram and the edge list into the doc; the table's problems, if any."""
    doc = DOC.read_text()
    missing = [b for b in ("module-diagram", "module-edges") if block(doc, b) is None]
    if missing:
        return [f"{DOC_NAME} has no {' or '.join(missing)} block to write into"]
    fixed = replace_block(replace_block(doc, "module-diagram", diagram_lines(rows)),
                          "module-edges", edge_lines(edges))
    DOC.write_text(fixed)
    print(f"check_layering: {DOC_NAME}: " +
          ("diagram and edge list written" if fixed != doc else "already up to date"))
    return check_table(fixed, known)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--print", action="store_true",
                        help="print the diagram and the edge list and exit")
    action.add_argument("--fix", action="store_true",
                        help=f"write the diagram and the edge list into {DOC_NAME}")
    args = parser.parse_args()
    known = set(modules())
    edges = {m: declared_edges(m, known) for m in known}
    links = dict(edges, **{APP: declared_edges(APP, known)})
    rows = rows_of(edges, links[APP])
    problems = check_build(known, edges) + check_config_reach()
    if problems and (args.print or args.fix):
        problems.append("the build's graph is not sound: nothing printed or written")
    elif args.print:
        print("<!-- module-diagram -->\n```", *diagram_lines(rows), "```",
              "<!-- /module-diagram -->\n\n<!-- module-edges -->\n```", *edge_lines(edges),
              "```\n<!-- /module-edges -->", sep="\n")
        return 0
    elif args.fix:
        problems = fix_doc(rows, edges, known)
    else:
        doc = DOC.read_text()
        drawn = check_diagram(doc, rows, links) + check_edge_list(doc, edges)
        problems += check_table(doc, known) + drawn
        if drawn:
            problems.append("`python3 scripts/check_layering.py --fix` writes the build's "
                            f"diagram and edge list into {DOC_NAME}")
    for problem in problems:
        print(f"check_layering: {problem}", file=sys.stderr)
    if not problems and not args.fix:
        print(f"check_layering: {len(known)} modules, "
              f"{sum(len(e) for e in edges.values())} declared edges, all used, "
              f"every cross-module include declared, no cycle, config reaching only config "
              f"headers; {DOC_NAME}'s module table, "
              "diagram and edge list agree with the build")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
