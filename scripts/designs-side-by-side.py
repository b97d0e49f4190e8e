#!/usr/bin/env python3
"""Validations of different excitation designs side by side, on the same noise seeds
(docs/identify.md, "Designs side by side"): per parameter the spread of the whole-arm estimates
over the seeds relative to the truth, how many estimates are more than 2% off, the largest
error; then the deviations reported against that spread, the held-out MAE and the fit time.
  scripts/designs-side-by-side.py SEEDS NAME=DIR [NAME=DIR]...
Each DIR is a scripts/whole-arm-validation.sh --whole-only output of at least SEEDS seeds."""
import json
import math
import statistics
import sys

from identification_fields import read_ident

if len(sys.argv) < 3 or not sys.argv[1].isdigit() or any("=" not in a for a in sys.argv[2:]):
    sys.exit(__doc__)
seeds = int(sys.argv[1])
if seeds < 2:
    sys.exit("designs-side-by-side.py: at least 2 seeds, for a spread")
runs = [a.split("=", 1) for a in sys.argv[2:]]
short = {"torque_constant_nm_per_a": "k_t", "resistance_ohm": "R", "armature_kg_m2": "J_a",
         "coulomb_nm": "tau_c", "static_nm": "tau_s", "viscous_nm_s_per_rad": "b"}


def load(out):
    with open(f"{out}/truth.json") as f:
        truth = json.load(f)
    fits = []
    for s in range(1, seeds + 1):
        d = f"{out}/seed{s}"
        with open(f"{d}/whole-arm.json") as f:
            w = json.load(f)
        w["params"] = {j: read_ident(f"{d}/whole-arm/{j}.identification.yaml")
                       for j in truth["joints"]}
        fits.append(w)
    rows = {}  # (joint, parameter) -> (truth, values, reported deviations)
    for j, params in truth["joints"].items():
        for name, t in params.items():
            rows[(j, short[name])] = (t, [w["params"][j][name][0] for w in fits],
                                      [w["params"][j][name][1] for w in fits])
    rows[("payload", "mass")] = (truth["payload_mass_kg"],
                                 [w["payload"]["mass_kg"] for w in fits],
                                 [w["payload"]["mass_stddev_kg"] for w in fits])
    return rows, fits


data = [(name, *load(out)) for name, out in runs]
keys = list(data[0][1])
print(f"Spread over {seeds} seeds [% of the truth] | estimates more than 2% off | largest "
      "|error| [%], per design:\n")
print("| joint | parameter | " + " | ".join(n for n, _, _ in data) + " |")
print("| --- | --- | " + " | ".join("---" for _ in data) + " |")
summary = {n: {"off": 0, "worst": 0.0, "ratios": []} for n, _, _ in data}
for k in keys:
    cells = []
    for n, rows, _ in data:
        t, v, dev = rows[k]
        err = [100.0 * (x / t - 1.0) for x in v]
        spread = statistics.stdev(v)
        off = sum(abs(e) > 2.0 for e in err)
        worst = max(abs(e) for e in err)
        summary[n]["off"] += off
        summary[n]["worst"] = max(summary[n]["worst"], worst)
        summary[n]["ratios"].append(statistics.mean(dev) / spread)
        cells.append(f"{100.0 * spread / t:.2f} \\| {off} \\| {worst:.2f}")
    print(f"| {k[0]} | {k[1]} | " + " | ".join(cells) + " |")
print()
print("| | " + " | ".join(n for n, _, _ in data) + " |")
print("| --- | " + " | ".join("---" for _ in data) + " |")
total = len(keys) * seeds


def row(label, f):
    print(f"| {label} | " + " | ".join(f(n, rows, fits) for n, rows, fits in data) + " |")


row("estimates within 2%", lambda n, r, f: f"{total - summary[n]['off']} of {total}")
row("largest error", lambda n, r, f: f"{summary[n]['worst']:.2f}%")
row("deviations within ×1.5 of the spread (on the mean)",
    lambda n, r, f: f"{sum(1 / 1.5 <= x <= 1.5 for x in summary[n]['ratios'])} of {len(keys)} "
    f"({min(summary[n]['ratios']):.2f}–{max(summary[n]['ratios']):.2f}, geometric mean "
    f"{statistics.geometric_mean(summary[n]['ratios']):.2f})")


def held_out(fits):
    worst = 0.0
    for w in fits:
        for log in w["logs"]:
            if log["role"] == "holdout":
                worst = max(worst, max(log["mae_rad"]))
    return worst


row("largest held-out MAE [mrad]", lambda n, r, f: f"{1e3 * held_out(f):.2f}")
row("fit time [s], mean (range)",
    lambda n, r, f: f"{statistics.mean(w['fit_time_s'] for w in f):.1f} "
    f"({min(w['fit_time_s'] for w in f):.1f}–{max(w['fit_time_s'] for w in f):.1f})")
chance = math.erf(math.log(1.5) * math.sqrt(seeds - 1)) * len(keys)
print(f"\n(exact deviations would be within ×1.5 of {seeds} seeds' spread for about {chance:.1f} "
      f"of {len(keys)} by chance)")
