#!/usr/bin/python3
"""What calling the toolkit from Python costs (docs/python.md, "Overhead"):

  1. one controller step() from Python (ControlInput/ControlOutput filled in place) against
     the same step called from C++ (smc._core._step_repeatedly), per call;
  2. one ControlLoop.step() from Python (six numpy arrays in) against the same from C++;
  3. smc.simulate() (and writing its CSV) against `smc simulate` on the same scenario, and
     smc.simulate_closed_loop() against `smc simulate --controller`.

Each pair is measured side by side, interleaved, `--repeat` times; the medians are reported
(a shared machine is noisy: compare the ratios of one run, not figures across runs).

  PYTHONPATH=build/release/python /usr/bin/python3 bench/python_overhead.py \\
      --smc build/release/apps/smc [--repeat 5] [--json out.json]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import smc
import smc._core


def controller_step(repeat, calls):
    robot = smc.load_robot("cool3")
    gains = smc.load_gain_file(os.path.join(os.path.dirname(__file__), "..", "tune", "gains",
                                            "cool3-abnftsmc.gains.yaml"))
    c = smc.controller_from_gain_file(gains, robot)
    inp, out = smc.ControlInput(3), smc.ControlOutput(3)
    inp.q[:] = robot.home_rad
    inp.q_d[:] = robot.home_rad + 0.01
    c.reset(inp.q, inp.qd)
    py, cpp = [], []
    step = c.step
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(calls):
            step(inp, out)
        py.append((time.perf_counter() - t0) / calls)
        cpp.append(smc._core._step_repeatedly(c, inp, out, calls) / calls)
    return statistics.median(py), statistics.median(cpp)


def loop_step(repeat, calls):
    robot = smc.load_robot("cool3")
    gains = smc.load_gain_file(os.path.join(os.path.dirname(__file__), "..", "tune", "gains",
                                            "cool3-abnftsmc.gains.yaml"))
    loop = smc.ControlLoop.from_gain_file(gains, robot)
    q = robot.home_rad.copy()
    zero = np.zeros(3)
    loop.reset(q, zero)
    py, cpp = [], []
    step = loop.step
    for _ in range(repeat):
        t0 = time.perf_counter()
        for k in range(calls):
            step(0.002 * k, q, zero, zero, q, zero)
        py.append((time.perf_counter() - t0) / calls)
        cpp.append(smc._core._loop_step_repeatedly(loop, calls) / calls)
    return statistics.median(py), statistics.median(cpp)


def simulate(smc_bin, repeat, duration_s, closed_loop):
    robot = smc.load_robot("cool3")
    trajectory = smc.excitation(robot, duration_s=duration_s)
    gains = os.path.join(os.path.dirname(__file__), "..", "tune", "gains",
                         "cool3-abnftsmc.gains.yaml")
    py, cli = [], []
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "log.csv")
        args = [smc_bin, "simulate", "--robot", "cool3", "--duration", str(duration_s),
                "--out", out, "--quiet"]
        if closed_loop:
            args += ["--controller", "abnftsmc", "--gains", gains]
            gain_file = smc.load_gain_file(gains)
        for _ in range(repeat):
            t0 = time.perf_counter()
            if closed_loop:
                r = smc.simulate_closed_loop(robot, trajectory, gains=gain_file)
                assert len(r["time_s"]) > 0
            else:
                log, _ = smc.simulate(robot, trajectory)
                log.write_csv(out)
            py.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            subprocess.run(args, check=True)
            cli.append(time.perf_counter() - t0)
    return statistics.median(py), statistics.median(cli)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--smc", required=True, help="the smc command line (build/release/apps/smc)")
    p.add_argument("--repeat", type=int, default=5, help="interleaved repetitions (median)")
    p.add_argument("--calls", type=int, default=200000, help="step() calls per repetition")
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    p.add_argument("--json", help="also write the figures to this file")
    a = p.parse_args()
    if not os.path.exists(a.smc):
        sys.exit(f"python_overhead.py: --smc {a.smc}: no such file")
    res = {}
    py, cpp = controller_step(a.repeat, a.calls)
    res["controller_step"] = {"python_us": 1e6 * py, "cpp_us": 1e6 * cpp, "overhead_us": 1e6 * (py - cpp)}
    py, cpp = loop_step(a.repeat, a.calls)
    res["control_loop_step"] = {"python_us": 1e6 * py, "cpp_us": 1e6 * cpp, "overhead_us": 1e6 * (py - cpp)}
    for closed in (False, True):
        py, cli = simulate(a.smc, a.repeat, a.duration, closed)
        key = "simulate_closed_loop" if closed else "simulate_open_loop"
        res[key] = {"python_s": py, "cli_s": cli, "ratio": py / cli, "duration_s": a.duration}
    print(f"smc {smc.__version__}, medians of {a.repeat} interleaved repetitions")
    for key in ("controller_step", "control_loop_step"):
        r = res[key]
        print(f"  {key:22s} Python {r['python_us']:7.3f} us   C++ {r['cpp_us']:7.3f} us   "
              f"overhead {r['overhead_us']:6.3f} us per call")
    for key in ("simulate_open_loop", "simulate_closed_loop"):
        r = res[key]
        print(f"  {key:22s} Python {r['python_s']:7.3f} s    command line {r['cli_s']:7.3f} s   "
              f"ratio {r['ratio']:.3f}  ({r['duration_s']:g} s simulated)")
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(res, f, indent=2)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
