#!/usr/bin/env python3
"""The table of scripts/whole-arm-validation.sh: whole-arm against one-joint fits on the same
logs, every parameter's error against the truth, the reported deviation against the spread over
noise seeds, held-out MAE per joint and fit times.
  scripts/whole-arm-table.py OUT_DIR SEEDS"""
import json
import os
import statistics
import sys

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


def read_ident(path):
    # The few fields needed from an smc-identification/1 file: "  name: {value: V, stddev: S"
    params = {}
    with open(path) as f:
        for line in f:
            s = line.strip()
            if ": {value:" in s:
                name, rest = s.split(": {", 1)
                fields = dict(kv.split(": ", 1) for kv in rest.rstrip("}").split(", "))
                params[name] = (float(fields["value"]), float(fields.get("stddev", "nan")))
    return params


whole, one = [], []
for s in range(1, seeds + 1):
    d = f"{out}/seed{s}"
    w = load(f"{d}/whole-arm.json")
    w["params"] = {j: read_ident(f"{d}/whole-arm/{j}.identification.yaml") for j in joints}
    whole.append(w)
    # --whole-only runs have no one-joint fits: their column shows "-".
    one.append({j: load(f"{d}/one-{j}.json") for j in joints
                if os.path.exists(f"{d}/one-{j}.json")})


def pct(x, t):
    return 100.0 * (x / t - 1.0)


def mean_pct(values, t):
    return f"{statistics.mean([pct(v, t) for v in values]):+.1f}%" if values else "-"


def mean_mrad(values):
    return f"{1e3 * statistics.mean(values):.2f}" if values else "-"


print(f"## Whole arm against one joint at a time, {seeds} noise seed(s), same logs\n")
print("Error against the truth, mean over seeds (whole arm | one joint); the whole arm's "
      "reported deviation against the standard deviation of its estimates over the seeds.\n")
print("| joint | parameter | truth | whole arm | one joint | whole-arm σ reported | σ over seeds | ratio |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for j in joints:
    for name, t in truths[j].items():
        wv = [w["params"][j][name][0] for w in whole]
        ws = [w["params"][j][name][1] for w in whole]
        ov = [o[j]["parameters"][name]["value"] for o in one if j in o]
        spread = statistics.stdev(wv) if len(wv) > 1 else float("nan")
        rep = statistics.mean(ws)
        ratio = rep / spread if spread == spread and spread > 0 else float("nan")
        print(f"| {j} | {short[name]} | {t:.4g} | {statistics.mean([pct(v, t) for v in wv]):+.1f}% | "
              f"{mean_pct(ov, t)} | {rep:.3g} | {spread:.3g} | {ratio:.2f} |")
pm = [w["payload"]["mass_kg"] for w in whole]
ps = [w["payload"]["mass_stddev_kg"] for w in whole]
spread = statistics.stdev(pm) if len(pm) > 1 else float("nan")
print(f"| payload | mass | {payload_truth} | {statistics.mean([pct(v, payload_truth) for v in pm]):+.1f}% | "
      f"(not fitted) | {statistics.mean(ps):.3g} | {spread:.3g} | "
      f"{(statistics.mean(ps) / spread) if spread == spread and spread > 0 else float('nan'):.2f} |")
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
