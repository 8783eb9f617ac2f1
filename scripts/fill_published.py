#!/usr/bin/env python3
"""Writes the paper's published numbers and table layout into the paper's batch configs.

    python3 scripts/fill_published.py ../shared/data/paper/published_results.csv

For every entry of experiments/paper/table3.yaml and experiments/paper/warehouse.yaml
(named <dataset>_<sequence>_<projection>_<head>), sets
    published: {recall_at_1, max_f1, auc, source}   from the CSV (Table III / WAREHOUSE table)
    table: {block, row_group, row, column}          the paper's layout for summary.tex
                                                     (columns named as in the paper)
and fails when an entry has no row in the CSV or a CSV row has no entry. Baseline entries
(<dataset>_<sequence>_scan_context) have no published numbers and are left as they are. The CSV names
sequences as the paper does (RB01, S1); the configs keep the readers' names (Roundabout01,
warehouse01). Standard library only; the files are edited as text, comments kept.
"""
import csv
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FILES = {"experiments/paper/table3.yaml": "Table III",
         "experiments/paper/warehouse.yaml": "WAREHOUSE table"}
# The paper's sequence names -> the readers' (config) names.
SEQUENCE_NAMES = {"RB01": "Roundabout01", "RB02": "Roundabout02", "RB03": "Roundabout03",
                  "S1": "warehouse01"}
BLOCKS = {"kitti": "KITTI", "nclt": "NCLT", "helipr": "HeLiPR", "warehouse": "WAREHOUSE"}
HEADS = {"netvlad": "NetVLAD", "mean_std": "Mean+Std"}
PROJECTIONS = {"bev": "BEV", "polar": "Polar", "range": "Range", "front": "Front view"}
ENTRY = re.compile(r"^    - name: (\S+)\s*$")
NAME = re.compile(r"^(kitti|nclt|helipr|warehouse)_(.+)_(bev|polar|range|front)_(netvlad|mean_std)$")


def read_published(path):
    rows = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            sequence = SEQUENCE_NAMES.get(row["sequence"], row["sequence"])
            key = f"{row['dataset']}_{sequence}_{row['projection']}_{row['head']}"
            if key in rows:
                raise SystemExit(f"fill_published.py: {path}: {key} appears twice")
            rows[key] = row
    return rows


def fill(path, source, published, used):
    with open(path) as f:
        lines = f.read().splitlines()
    out = []
    i = 0
    while i < len(lines):
        match = ENTRY.match(lines[i])
        if not match:
            out.append(lines[i])
            i += 1
            continue
        name = match.group(1)
        block = [lines[i]]
        i += 1
        if name.endswith("_scan_context"):  # a baseline: no published numbers, kept as it is
            while i < len(lines) and lines[i].startswith("      ") and not ENTRY.match(lines[i]):
                block.append(lines[i])
                i += 1
            out.extend(block)
            continue
        while i < len(lines) and lines[i].startswith("      ") and not ENTRY.match(lines[i]):
            if not lines[i].lstrip().startswith(("published:", "table:")):
                block.append(lines[i])
            i += 1
        parts = NAME.match(name)
        if not parts or name not in published:
            raise SystemExit(f"fill_published.py: {path}: entry {name} has no row in the CSV")
        dataset, _, projection, head = parts.groups()
        row = published[name]
        used.add(name)
        block.append(f"      published: {{recall_at_1: {row['recall_at_1']}, max_f1: {row['max_f1']}, "
                     f"auc: {row['auc']}, source: \"{source}\"}}")
        block.append(f"      table: {{block: \"{BLOCKS[dataset]}\", row_group: \"{HEADS[head]}\", "
                     f"row: \"{PROJECTIONS[projection]}\", column: \"{row['sequence']}\"}}")
        out.extend(block)
    temp = path + ".tmp"
    with open(temp, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(temp, path)


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    published = read_published(sys.argv[1])
    used = set()
    for relative, source in FILES.items():
        fill(os.path.join(ROOT, relative), source, published, used)
    missing = sorted(set(published) - used)
    if missing:
        raise SystemExit(f"fill_published.py: CSV rows without an entry: {', '.join(missing)}")
    print(f"fill_published.py: {len(used)} entries filled in {', '.join(FILES)}")


if __name__ == "__main__":
    main()
