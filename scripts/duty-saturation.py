#!/usr/bin/env python3
"""Each joint's share of samples at full duty (|pwm| >= 0.999 of the limit) in a SPEC §7 log
(docs/identify.md, "Designs side by side": how far a design's amplitude saturates the servos).
  scripts/duty-saturation.py LOG.csv"""
import csv
import sys

if len(sys.argv) != 2:
    sys.exit(__doc__)
with open(sys.argv[1]) as f:
    rows = list(csv.reader(line for line in f if not line.startswith("#")))
header, data = rows[0], rows[1:]
for name in header:
    if name.startswith("pwm."):
        i = header.index(name)
        full = sum(abs(float(r[i])) >= 0.999 for r in data)
        print(f"{name[4:]}: {100.0 * full / len(data):.2f}% of {len(data)} samples at full duty")
