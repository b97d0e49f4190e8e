#!/usr/bin/env python3
"""How far whole-arm fits are from a known truth, in their own reported deviations
(docs/identify.md, "A model error biases the estimates beyond any deviation"): per fit, over
the servo parameters, the median of |estimate − truth| / deviation, how many are within two
deviations, and the largest relative error.
  scripts/errors-in-deviations.py VALIDATION_DIR FIT_DIR...
VALIDATION_DIR/truth.json is the truth (scripts/whole-arm-validation.sh writes it); each FIT_DIR
is an `smc identify --whole-arm --out FIT_DIR` output."""
import json
import statistics
import sys

from identification_fields import read_ident

if len(sys.argv) < 3:
    sys.exit(__doc__)
with open(f"{sys.argv[1]}/truth.json") as f:
    truth = json.load(f)["joints"]
for d in sys.argv[2:]:
    z, rel = [], []
    for joint, values in truth.items():
        fitted = read_ident(f"{d}/{joint}.identification.yaml")
        for name, true_value in values.items():
            estimate, stddev = fitted[name]
            z.append(abs(estimate - true_value) / stddev)
            rel.append(abs(estimate - true_value) / abs(true_value))
    print(f"{d}: |error| / deviation median {statistics.median(z):.2f}, "
          f"{sum(x < 2.0 for x in z)} of {len(z)} within 2 deviations, "
          f"largest error {100.0 * max(rel):.2f}%")
