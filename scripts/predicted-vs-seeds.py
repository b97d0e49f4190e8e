#!/usr/bin/env python3
"""The design's predicted deviations against the spread over noise seeds (docs/identify.md,
"Designs side by side"): smc.whole_arm_information of seed 1's three training logs at the
truth's values (continuous readings), times seed 1's residual RMS, against the standard
deviation of the whole-arm estimates over the seeds. Needs the Python module (PYTHONPATH).
  scripts/predicted-vs-seeds.py OUT SEEDS     (OUT: a scripts/whole-arm-validation.sh output)"""
import json
import os
import statistics
import sys

import smc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from identification_fields import read_ident  # noqa: E402

if len(sys.argv) != 3 or not sys.argv[2].isdigit() or int(sys.argv[2]) < 2:
    sys.exit(__doc__)
out, seeds = sys.argv[1], int(sys.argv[2])
truth = smc.load_robot(f"{out}/truth.yaml")
info = smc.whole_arm_information(truth, [f"{out}/seed1/train{d}.csv" for d in (1, 2, 3)])
with open(f"{out}/seed1/whole-arm.json") as f:
    sigma = json.load(f)["residual_rms_rad"]
with open(f"{out}/truth.json") as f:
    tj = json.load(f)
short = {"torque_constant_nm_per_a": "k_t", "resistance_ohm": "R", "armature_kg_m2": "J_a",
         "coulomb_nm": "tau_c", "static_nm": "tau_s", "viscous_nm_s_per_rad": "b"}
rows = []
for j, params in tj["joints"].items():
    for name, t in params.items():
        v = [read_ident(f"{out}/seed{s}/whole-arm/{j}.identification.yaml")[name][0]
             for s in range(1, seeds + 1)]
        rows.append((f"{j} {short[name]}", t, statistics.stdev(v),
                     sigma * info["deviation_per_rad"][f"{j}.{name}"]))
masses = []
for s in range(1, seeds + 1):
    with open(f"{out}/seed{s}/whole-arm.json") as f:
        masses.append(json.load(f)["payload"]["mass_kg"])
rows.append(("payload mass", tj["payload_mass_kg"], statistics.stdev(masses),
             sigma * info["deviation_per_rad"]["payload.mass_kg"]))
print(f"| parameter | spread over {seeds} seeds | predicted | ratio |")
print("| --- | --- | --- | --- |")
ratios = []
for name, t, spread, predicted in rows:
    ratios.append(predicted / spread)
    print(f"| {name} | {100 * spread / t:.2f}% | {100 * predicted / t:.2f}% | "
          f"{predicted / spread:.2f} |")
print(f"\nσ = seed 1's residual RMS, {1e3 * sigma:.3f} mrad. Predicted / spread: "
      f"{sum(1 / 1.5 <= r <= 1.5 for r in ratios)} of {len(ratios)} within a factor 1.5 "
      f"({min(ratios):.2f}–{max(ratios):.2f}, geometric mean "
      f"{statistics.geometric_mean(ratios):.2f}); worst-informed {info['worst_parameter']}, "
      f"{100 * sigma * info['worst_relative_deviation_per_rad']:.2f}%")
