#!/usr/bin/env python3
"""Averages the measured positions of logs that differ only in their sensor noise: the same
plant, design and options, other --seed. What is left is the mean reading at every sample, the
plant's motion plus the mean of its rounding, with the noise's variance divided by the number of
logs. A fit to the average shows where the estimator converges as the noise averages out, its
scatter gone (docs/identify.md, "Whole arm": a bias of the model, not of one noise draw).
  scripts/average-logs.py OUT.csv LOG.csv LOG.csv...
Every log must have the same comments (but `# seed:`), columns, times, goals and duty (the plant's noise does not
feed back: its firmware reads the noise-free encoder); the q.<joint> columns are averaged, the
first log's other columns kept. Written atomically (OUT.csv.tmp, then renamed)."""
import csv
import math
import os
import sys


def read(path):
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    if not rows:
        sys.exit(f"average-logs.py: {path}: no header")
    return comments, rows[0], rows[1:]


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    out, paths = sys.argv[1], sys.argv[2:]
    comments, header, first = read(paths[0])
    q_columns = [i for i, name in enumerate(header) if name.startswith("q.")]
    if not q_columns:
        sys.exit(f"average-logs.py: {paths[0]}: no q.<joint> column")
    sums = [[0.0] * len(q_columns) for _ in first]
    seeds = []
    for path in paths:
        c, h, rows = read(path)
        seeds += [line.split(":", 1)[1].strip() for line in c if line.startswith("# seed:")]
        if h != header or len(rows) != len(first):
            sys.exit(f"average-logs.py: {path}: other columns or rows than {paths[0]}")
        same = [line for line in c if not line.startswith("# seed:")]
        if same != [line for line in comments if not line.startswith("# seed:")]:
            sys.exit(f"average-logs.py: {path}: other comment lines (robot, options) than "
                     f"{paths[0]}: not the same plant run")
        for line, (row, base) in enumerate(zip(rows, first), start=len(c) + 2):
            if len(row) != len(header):
                sys.exit(f"average-logs.py: {path}:{line}: {len(row)} fields, expected "
                         f"{len(header)}")
            for k, i in enumerate(q_columns):
                try:
                    value = float(row[i])
                except ValueError:
                    value = math.nan
                if not math.isfinite(value):
                    sys.exit(f"average-logs.py: {path}:{line}: {header[i]} is not a finite number")
                sums[line - len(c) - 2][k] += value
            for i, (a, b) in enumerate(zip(row, base)):
                if i not in q_columns and a != b:
                    sys.exit(f"average-logs.py: {path}:{line}: {header[i]} differs from "
                             f"{paths[0]} ({a} against {b}): not the same plant run")
    tmp = out + ".tmp"
    with open(tmp, "w", newline="") as f:
        for line in comments:
            if line.startswith("# seed:"):
                line = f"# seed: the mean of {len(paths)} logs, seeds {' '.join(seeds)}"
            f.write(line + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for row, s in zip(first, sums):
            row = list(row)
            for k, i in enumerate(q_columns):
                row[i] = repr(s[k] / len(paths))
            w.writerow(row)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
