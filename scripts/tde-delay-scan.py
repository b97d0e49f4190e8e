#!/usr/bin/env python3
"""TDE alignment table of docs/control.md: RMS error and goal total variation of TDC and
ABNFTSMC on `smc simulate`'s default cool3 scenario (+50% payload, 2 ms bus latency) for
several M̄ and stated loop delays (the tde_delay_s gain; 0 = the textbook pairing with the last
period's torque). Each cell is one `smc simulate --controller C --gains FILE` run with the
controller's default gains and the overrides named.

    scripts/tde-delay-scan.py [--smc build/release/apps/smc]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROWS = [
    ("tdc", "default M̄ (0.15 × M_ii)", {}),
    ("tdc", "M̄ = 0.02", {"m_bar": "0.02"}),
    ("tdc", "M̄ = nominal M_ii, q̈ filter 10 Hz", {"m_bar": "[0.0494, 0.0763, 0.0231]",
                                                   "accel_filter_hz": "10"}),
    ("abnftsmc", "default M̄ (0.15 × M_ii)", {}),
    ("abnftsmc", "M̄ = 0.02", {"m_bar": "0.02"}),
    ("abnftsmc", "M̄ = nominal M_ii, q̈ filter 20 Hz", {"m_bar": "[0.0494, 0.0763, 0.0231]",
                                                        "accel_filter_hz": "20"}),
]
DELAYS_S = ["0", "0.002", "0.003", "0.004"]


def run(smc, tmp, controller, gains):
    path = os.path.join(tmp, "g.yaml")
    with open(path, "w") as f:
        f.write("schema: smc-gains/1\ncontroller: %s\ncontrol_period_s: 0.002\n" % controller)
        f.write("joints: [base_yaw, shoulder, elbow]\ngains:\n")
        for k, v in sorted(gains.items()):
            f.write("  %s: %s\n" % (k, v))
        f.write("converter: {kind: dynamic, lookahead_s: 0.003}\n")
    subprocess.run([smc, "gains", "stamp", path, "--robot", "cool3"], check=True, capture_output=True)
    out = os.path.join(tmp, "s.json")
    subprocess.run([smc, "simulate", "--controller", controller, "--gains", path, "--quiet",
                    "--out", os.path.join(tmp, "s.csv"), "--json", out], check=True)
    with open(out) as f:
        d = json.load(f)
    return 1e3 * d["rms_error_rad"], d["tv_cmd_rad_per_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smc", default="build/release/apps/smc")
    a = ap.parse_args()
    print("| controller | M̄ | " + " | ".join(
        "tde_delay_s = " + ("0 (textbook)" if d == "0" else "%g ms" % (float(d) * 1e3))
        for d in DELAYS_S) + " |")
    print("| --- | --- |" + " --- |" * len(DELAYS_S))
    with tempfile.TemporaryDirectory() as tmp:
        for controller, label, overrides in ROWS:
            cells = []
            for d in DELAYS_S:
                g = dict(overrides)
                g["tde_delay_s"] = d
                rms, tv = run(a.smc, tmp, controller, g)
                cells.append("%.2f mrad, %.1f rad/s" % (rms, tv))
            print("| %s | %s | %s |" % (controller, label, " | ".join(cells)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
