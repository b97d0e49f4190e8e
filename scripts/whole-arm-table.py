#!/usr/bin/env python3
"""The table of scripts/whole-arm-validation.sh: whole-arm against one-joint fits on the same
logs, every parameter's error against the truth, the reported deviation against the spread over
noise seeds, held-out MAE per joint and fit times.
  scripts/whole-arm-table.py OUT_DIR SEEDS"""
import json
import math
import os
import statistics
import sys

from identification_fields import read_ident

out, seeds = sys.argv[1], int(sys.argv[2])
# The truth the validation's plant ran with (written by scripts/whole-arm-validation.sh).
with open(f"{out}/truth.json") as f:
    truth_file = json.load(f)
joints = list(truth_file["joints"])
truths = truth_file["joints"]
short = {"torque_constant_nm_per_a": "k_t", "resistance_ohm": "R", "armature_kg_m2": "J_a",
         "coulomb_nm": "tau_c", "static_nm": "tau_s", "viscous_nm_s_per_rad": "b"}
payload_truth = truth_file["payload_mass_kg"]


def load(path):
    with open(path) as f:
        return json.load(f)


whole, one = [], []
for s in range(1, seeds + 1):
    d = f"{out}/seed{s}"
    w = load(f"{d}/whole-arm.json")
    w["params"] = {j: read_ident(f"{d}/whole-arm/{j}.identification.yaml") for j in joints}
    whole.append(w)
    # --whole-only runs have no one-joint fits: their column shows "-".
    one.append({j: load(f"{d}/one-{j}.json") for j in joints
                if os.path.exists(f"{d}/one-{j}.json")})


# The whole-arm fit to the mean of the seeds' training logs (the noise averaged out), if made.
average = None
if os.path.exists(f"{out}/average/whole-arm.json"):
    average = load(f"{out}/average/whole-arm.json")
    average["params"] = {j: read_ident(f"{out}/average/whole-arm/{j}.identification.yaml")
                         for j in joints}


def pct(x, t):
    return 100.0 * (x / t - 1.0)


def mean_pct(values, t):
    return f"{statistics.mean([pct(v, t) for v in values]):+.1f}%" if values else "-"


def mean_mrad(values):
    return f"{1e3 * statistics.mean(values):.2f}" if values else "-"


print(f"## Whole arm against one joint at a time, {seeds} noise seed(s), same logs\n")
print("Error against the truth, mean over seeds ± its standard error (the spread over the seeds "
      "/ √seeds), and how many seeds' fits are within 2% (whole arm | one joint's mean); the "
      "whole arm's reported deviation against the standard deviation of its estimates over "
      f"the seeds (with {seeds} seeds that spread is itself uncertain by about "
      f"{100 / (2 * max(seeds - 1, 1)) ** 0.5:.0f}%). \"Mean logs\": the whole arm fitted to the "
      "mean of the seeds' training logs, their noise averaged out.\n")
print("| joint | parameter | truth | whole arm | within 2% | mean logs | one joint | "
      "whole-arm σ reported | σ over seeds | ratio |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def whole_cells(values, t):
    # mean error ± its standard error, and the seeds within 2% of the truth
    errors = [pct(v, t) for v in values]
    se = statistics.stdev(errors) / len(errors) ** 0.5 if len(errors) > 1 else float("nan")
    within = sum(abs(e) <= 2.0 for e in errors)
    return f"{statistics.mean(errors):+.1f}% ± {se:.1f}", f"{within} of {len(errors)}"


ratios = []  # every parameter's σ reported / σ over seeds (the summary line below)
for j in joints:
    for name, t in truths[j].items():
        wv = [w["params"][j][name][0] for w in whole]
        ws = [w["params"][j][name][1] for w in whole]
        ov = [o[j]["parameters"][name]["value"] for o in one if j in o]
        spread = statistics.stdev(wv) if len(wv) > 1 else float("nan")
        rep = statistics.mean(ws)
        ratio = rep / spread if spread == spread and spread > 0 else float("nan")
        ratios.append(ratio)
        mean_cell, within_cell = whole_cells(wv, t)
        av = f"{pct(average['params'][j][name][0], t):+.1f}%" if average else "-"
        print(f"| {j} | {short[name]} | {t:.4g} | {mean_cell} | {within_cell} | {av} | "
              f"{mean_pct(ov, t)} | {rep:.3g} | {spread:.3g} | {ratio:.2f} |")
pm = [w["payload"]["mass_kg"] for w in whole]
ps = [w["payload"]["mass_stddev_kg"] for w in whole]
spread = statistics.stdev(pm) if len(pm) > 1 else float("nan")
mean_cell, within_cell = whole_cells(pm, payload_truth)
av = f"{pct(average['payload']['mass_kg'], payload_truth):+.1f}%" if average else "-"
print(f"| payload | mass | {payload_truth} | {mean_cell} | {within_cell} | {av} | "
      f"(not fitted) | {statistics.mean(ps):.3g} | {spread:.3g} | "
      f"{(statistics.mean(ps) / spread) if spread == spread and spread > 0 else float('nan'):.2f} |")
if spread == spread and spread > 0:
    ratios.append(statistics.mean(ps) / spread)
finite = [r for r in ratios if r == r and r > 0]
if finite:
    print(f"\nσ reported / σ over seeds: {sum(1 / 1.5 <= r <= 1.5 for r in finite)} of "
          f"{len(ratios)} within a factor 1.5 ({min(finite):.2f}–{max(finite):.2f}, geometric "
          f"mean {statistics.geometric_mean(finite):.2f})")
    if seeds > 1:
        # What exact deviations would reach by chance: the seeds' spread taken as log-normal,
        # its relative uncertainty 1/√(2(seeds − 1)) (docs/identify.md, "The bootstrap re-run").
        chance = math.erf(math.log(1.5) * math.sqrt(seeds - 1))
        print(f"(exact deviations would be within a factor 1.5 for about {chance * len(ratios):.1f} "
              f"of {len(ratios)} by chance, with {seeds} seeds' spread as the reference)")
print("\nHeld-out MAE per joint [mrad], mean over seeds (whole arm | one joint):\n")
print("| log | " + " | ".join(joints) + " |")
print("| --- | " + " | ".join("---" for _ in joints) + " |")
for role_name in ["steps.csv", "chirp.csv"]:
    cells = []
    for ji, j in enumerate(joints):
        wm = [next(l for l in w["logs"] if l["name"].endswith(role_name))["mae_rad"][ji] for w in whole]
        om = [next(l for l in o[j]["per_log"] if l["name"].endswith(role_name))["mae_rad"]
              for o in one if j in o]
        cells.append(f"{mean_mrad(wm)} \\| {mean_mrad(om)}")
    print(f"| {role_name} | " + " | ".join(cells) + " |")
print("\nFit time [s] (60 s of training logs), mean over seeds: whole arm "
      f"{statistics.mean([w['fit_time_s'] for w in whole]):.1f} "
      f"({statistics.mean([w['iterations'] for w in whole]):.0f} iterations); one joint "
      + ", ".join(f"{j} {statistics.mean([o[j]['fit_time_s'] for o in one if j in o]):.1f}"
                  if any(j in o for o in one) else f"{j} -" for j in joints))
print("Relative condition number of the whole-arm fit: "
      + ", ".join(f"{w['relative_condition_number']:.3g}" for w in whole))
times = [w["fit_time_s"] for w in whole]
print(f"Fit time per seed: {min(times):.1f}–{max(times):.1f} s; iterations "
      f"{min(w['iterations'] for w in whole)}–{max(w['iterations'] for w in whole)}")
fitted = [w["reading_noise_rad"] for w in whole if w.get("reading_noise_fitted")]
if fitted:
    sd = statistics.stdev(fitted) if len(fitted) > 1 else float("nan")
    reported = statistics.mean([w["reading_noise_stddev_rad"] for w in whole
                                if w.get("reading_noise_fitted")])
    print(f"Fitted reading noise: {1e3 * statistics.mean(fitted):.4f} mrad on average "
          f"({1e3 * min(fitted):.4f}–{1e3 * max(fitted):.4f}; spread {1e3 * sd:.4f}, "
          f"reported σ {1e3 * reported:.4f} on average)")
