#!/usr/bin/python3
"""Identify the shipped XL330 logs, tune a quick batch on the identified servo, and plot both.

  1. fits the load-dependent servo model to eight pendulum logs (Position P Gain 100 and 200),
     cross-validated leave-one-gain-out, and scores four held-out logs it never saw;
  2. writes a robot file for the pendulum rig whose joint uses that identification;
  3. tunes the ABNFTSMC-TDE on it (tune/batches/quick.yaml by default: a few evaluations, a
     demo; --batch tune/batches/cool3.yaml for a real run);
  4. runs the default and the tuned gains in closed loop on the simulated rig.

Plots (PNG, in --out): the held-out logs against the model's free rollout and its 95% band,
the tuner's best cost per evaluation, and the tracking error of default vs tuned gains.

  PYTHONPATH=build/release/python /usr/bin/python3 examples/python/identify_and_tune.py
"""

import argparse
import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import smc  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
XL330 = ROOT / "datasets" / "xl330-pendulum" / "processed"
TRAIN = [f"2026-01-15_10h28m{s}.json" for s in ("10", "17", "24", "32", "42", "49", "57")] + [
    "2026-01-15_10h29m04.json"]
HOLDOUT = [f"2026-01-15_10h29m{s}.json" for s in ("14", "21", "29", "37")]


def identify(out):
    print(f"identify: {len(TRAIN)} training logs, {len(HOLDOUT)} held out ...", flush=True)
    result = smc.identify([XL330 / f for f in TRAIN], holdout=[XL330 / f for f in HOLDOUT],
                          model="load-dependent")
    path = out / "xl330.identification.yaml"
    result.file.write(str(path))
    print(result.file.to_text())
    fig, axes = plt.subplots(len(HOLDOUT), 1, figsize=(9, 2.2 * len(HOLDOUT)), sharex=True)
    for ax, name in zip(axes, HOLDOUT):
        r = result.rollout(XL330 / name)
        ax.fill_between(r["time_s"], r["lower_rad"], r["upper_rad"], color="tab:orange",
                        alpha=0.3, label="95% band")
        ax.plot(r["time_s"], r["goal_rad"], color="0.6", lw=0.8, label="goal")
        ax.plot(r["time_s"], r["measured_rad"], color="k", lw=1.0, label="measured")
        ax.plot(r["time_s"], r["model_rad"], color="tab:orange", lw=1.0, label="model")
        mae = next(l["mae_rad"] for l in result.file.logs if l["name"].endswith(name))
        ax.set_title(f"held out: {name} (MAE {1e3 * mae:.1f} mrad)", fontsize=9)
        ax.set_ylabel("q [rad]")
    axes[0].legend(loc="upper right", fontsize=8, ncol=4)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "xl330-holdout.png", dpi=120)
    plt.close(fig)
    return path


def identified_robot(out, identification):
    """pendulum1's robot file with its joint's identification named (the URDF copied along)."""
    robots = ROOT / "plant" / "robots"
    text = (robots / "pendulum1.yaml").read_text()
    line = "  pendulum: {servo: XL330-M288, id: 1}"
    if line not in text:
        sys.exit(f"identify_and_tune.py: {robots / 'pendulum1.yaml'}: no line '{line}'")
    text = text.replace(line, "  pendulum: {servo: XL330-M288, id: 1, identification: "
                        f"{identification.name}}}")
    (out / "pendulum1.urdf").write_text((robots / "pendulum1.urdf").read_text())
    path = out / "pendulum1-identified.yaml"
    path.write_text(text)
    return path


def tune(out, robot_path, threads, batch):
    costs = []

    def progress(p):
        costs.append(p["best_cost"])
        print(f"\r  tune {p['job']}: evaluation {p['evaluation']}/{p['budget']}, best cost "
              f"{p['best_cost']:.5g}   ", end="", flush=True)

    summary = smc.tune(str(batch), str(out / "tune"), threads=threads, robot=str(robot_path),
                       progress=progress)
    print()
    job = summary["jobs"][0]
    print(f"  held out: cost {job['holdout_default_cost']:.5g} -> {job['holdout_tuned_cost']:.5g}, "
          f"gains: {job['gains_file']}")
    return pathlib.Path(job["gains_file"]), costs


def compare(out, robot_path, gains_path, costs):
    robot = smc.load_robot(str(robot_path))
    trajectory = smc.excitation(robot, duration_s=6.0, amplitude_rad=0.5)
    tuned = smc.load_gain_file(str(gains_path))
    runs = {
        "default gains": smc.simulate_closed_loop(robot, trajectory, "abnftsmc",
                                                  control_period_s=tuned.control_period_s),
        "tuned gains": smc.simulate_closed_loop(robot, trajectory, gains=tuned),
    }
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 3.5))
    ax0.plot(np.arange(1, len(costs) + 1), costs, marker=".")
    ax0.set_xlabel("evaluation")
    ax0.set_ylabel("best cost J")
    ax0.set_title("tuning: best cost so far", fontsize=9)
    for label, r in runs.items():
        err = 1e3 * (r["position_rad"][:, 0] - r["reference_rad"][:, 0])
        ax1.plot(r["time_s"], err, lw=0.8,
                 label=f"{label}: RMS {1e3 * r['summary']['rms_error_rad']:.2f} mrad")
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel("q - q_d [mrad]")
    payload = (f", its {robot.payload_mass_kg:g} kg payload x1.5 (not modelled)"
               if robot.payload_mass_kg > 0 else "")
    ax1.set_title(f"closed loop on the simulated {robot.name}{payload}", fontsize=9)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "tuned-vs-default.png", dpi=120)
    plt.close(fig)
    for label, r in runs.items():
        print(f"  {label:14s} RMS error {1e3 * r['summary']['rms_error_rad']:.2f} mrad")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="identify-and-tune-out", help="output directory")
    p.add_argument("--threads", type=int, default=2, help="tuning threads")
    p.add_argument("--batch", default=str(ROOT / "tune" / "batches" / "quick.yaml"),
                   help="tuning batch (its first job's controller is tuned on the rig; the "
                        "default is a few evaluations, tune/batches/cool3.yaml a real run)")
    a = p.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    identification = identify(out)
    robot_path = identified_robot(out, identification)
    gains_path, costs = tune(out, robot_path, a.threads, a.batch)
    compare(out, robot_path, gains_path, costs)
    print(f"written: {', '.join(sorted(os.listdir(out)))} in {out}")


if __name__ == "__main__":
    main()
