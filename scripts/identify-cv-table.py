#!/usr/bin/env python3
"""The model table of docs/identify.md, reproduced: every servo model of `smc identify` on the
shared XL330 logs, trained on the kp 100 and 200 logs, cross-validated leave-one-gain-out on
them (each model's segment length chosen by that CV), and only then scored on the kp 400 logs.
Also how far the parameters move between fits on fewer logs, in reported standard deviations.

    scripts/identify-cv-table.py [SMC] [--out DIR]      (SMC default build/release/apps/smc)
"""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
D = os.path.join(ROOT, "datasets/xl330-pendulum/processed")
K100 = ["2026-01-15_10h28m10", "2026-01-15_10h28m17", "2026-01-15_10h28m24", "2026-01-15_10h28m32"]
K200 = ["2026-01-15_10h28m42", "2026-01-15_10h28m49", "2026-01-15_10h28m57", "2026-01-15_10h29m04"]
K400 = ["2026-01-15_10h29m14", "2026-01-15_10h29m21", "2026-01-15_10h29m29", "2026-01-15_10h29m37"]
MODELS = ["coulomb-viscous", "stribeck", "load-dependent", "load-stiction", "load-asymmetric",
          "transfer-function"]


def paths(names):
    return [os.path.join(D, n + ".json") for n in names]


def identify(smc, work, tag, model, train, holdout, segments="0,1"):
    out = os.path.join(work, tag)
    cmd = [smc, "identify", "--quiet", "--model", model, "--segment", segments, "--logs",
           *paths(train), "--out", out, "--json", out + ".json"]
    if holdout:
        cmd += ["--holdout", *paths(holdout)]
    subprocess.run(cmd, check=True)
    with open(out + ".json") as f:
        return json.load(f)


def main():
    args = sys.argv[1:]
    smc = os.path.join(ROOT, "build/release/apps/smc")
    work = None
    while args:
        a = args.pop(0)
        if a == "--out":
            work = args.pop(0)
        else:
            smc = a
    work = work or tempfile.mkdtemp(prefix="smc-cv-table-")
    rows = []
    for m in MODELS:
        j = identify(smc, work, m, m, K100 + K200, K400)
        rows.append(j)
        print(f"  {m}: done ({j['label']})", file=sys.stderr)
    mrad = lambda x: f"{1e3 * x:.1f}"
    print("| model (segments chosen by CV) | train MAE | CV MAE (leave-one-gain-out) | CV / train "
          "| held-out MAE (kp 400) | torque-on: train / CV / held out | fit [s] |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for j in rows:
        chosen = next(x for x in j["models"] if x["label"] == j["label"])
        print(f"| {j['label']} | {mrad(j['train_mae_rad'])} | {mrad(j['cv_mae_rad'])} | "
              f"{j['cv_mae_rad'] / j['train_mae_rad']:.2f} | {mrad(j['holdout_mae_rad'])} | "
              f"{mrad(chosen['train_torque_on_mae_rad'])} / {mrad(chosen['cv_torque_on_mae_rad'])} / "
              f"{mrad(chosen['holdout_torque_on_mae_rad'])} | {j['fit_time_s']:.1f} |")
    print()
    print("Per log, the model CV keeps (out-of-fold MAE for the training logs, held-out MAE for "
          "kp 400), mrad:")
    best = min((j for j in rows if j["model"] != "transfer-function"), key=lambda j: j["cv_mae_rad"])
    chosen = next(x for x in best["models"] if x["label"] == best["label"])
    print(f"\n{best['label']}:")
    for f in chosen["cv_folds"]:
        print(f"  fold {f['label']} left out: " +
              ", ".join(f"{os.path.basename(l['name'])[-10:-5]} {mrad(l['mae_rad'])}" for l in f["logs"]))
    print("  held out: " + ", ".join(f"{os.path.basename(l['name'])[-10:-5]} {mrad(l['mae_rad'])}"
                                     for l in best["per_log"] if l["role"] == "holdout"))
    if "prediction_band" in best:
        b = best["prediction_band"]
        print(f"  95% band: {mrad(b['model_error_rad'])} mrad x (1 + {b['model_error_growth_per_rad']:g}/rad"
              f" |goal - model|), holds {100 * b['cv_coverage']:.1f}% in CV, "
              f"{100 * b['holdout_coverage']:.1f}% held out")
    # Parameter stability: one gain's logs against both, in the deviations the 8-log fit reports.
    seg = str(chosen["segment_s"])
    model = best["model"]
    all8 = identify(smc, work, "stab-all", model, K100 + K200, [], seg)
    print(f"\nParameters of {model} ({seg} s segments) fitted on one gain's four logs, minus the "
          "fit on all eight, in the eight-log fit's reported sigma (covariance inflation "
          f"{all8['covariance_inflation']:.2f}) and [in its cv_stddev]:")
    for tag, logs in (("kp 100", K100), ("kp 200", K200)):
        one = identify(smc, work, "stab-" + tag.replace(" ", ""), model, logs, [], seg)
        moves = []
        for name in ("torque_constant_nm_per_a", "resistance_ohm", "armature_kg_m2",
                     "load_friction_ratio"):
            a, b = all8["parameters"][name], one["parameters"][name]
            sd = a.get("stddev", 0.0)
            cs = a.get("cv_stddev", 0.0)
            cv = f" [{(b['value'] - a['value']) / cs:+.1f}]" if cs > 0 else ""
            moves.append(f"{name} {(b['value'] - a['value']) / sd:+.1f} sigma{cv}" if sd > 0
                         else f"{name} (at bound)")
        print(f"  {tag}: " + ", ".join(moves))


if __name__ == "__main__":
    main()
