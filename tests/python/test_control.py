"""Controllers, converters, the control loop and gain files from Python: the closed loop
gives the command line's numbers, a loop written in Python around smc.Plant and
smc.ControlLoop gives the C++ runner's numbers bit for bit, the static converter inverts
SPEC eq. (4), and bad gains name their gain and line."""

import subprocess

import numpy as np
import pytest

import smc
from conftest import GAINS, read_csv_columns, run_cli

ABNFTSMC = str(GAINS / "cool3-abnftsmc.gains.yaml")


def test_closed_loop_matches_the_command_line(tmp_path, smc_bin, cool3):
    out = tmp_path / "cl.csv"
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--controller", "abnftsmc", "--gains",
            ABNFTSMC, "--duration", 2, "--out", out, "--quiet")
    cli = read_csv_columns(out)
    gains = smc.load_gain_file(ABNFTSMC)
    r = smc.simulate_closed_loop(cool3, smc.excitation(cool3, duration_s=2.0), gains=gains)
    np.testing.assert_array_equal(r["time_s"], cli["t"])
    for j, name in enumerate(cool3.joint_names):
        np.testing.assert_array_equal(r["position_rad"][:, j], cli[f"q_true.{name}"])
        np.testing.assert_array_equal(r["goal_rad"][:, j], cli[f"q_cmd.{name}"])
        np.testing.assert_array_equal(r["torque_desired_nm"][:, j], cli[f"tau_d.{name}"])
    err = r["position_rad"] - r["reference_rad"]
    assert r["summary"]["rms_error_rad"] == pytest.approx(np.sqrt(np.mean(err ** 2)), rel=1e-9)
    assert r["summary"]["payload_scale"] == 1.5
    # The converter is told the file's lookahead, else the rule with the assumed 2 ms latency:
    # never the plant's own (hidden) latency.
    rule = 0.002 + gains.control_period_s / 2
    assert r["summary"]["converter_lookahead_s"] == pytest.approx(
        gains.lookahead_s if gains.lookahead_s is not None else rule)


def test_python_loop_is_the_cpp_runner(cool3):
    """The loop of control/closed_loop.cpp, written in Python: same numbers to the last bit."""
    gains = smc.load_gain_file(ABNFTSMC)
    trajectory = smc.excitation(cool3, duration_s=1.0)
    expected = smc.simulate_closed_loop(cool3, trajectory, gains=gains)
    actual_arm = smc.load_robot("cool3", payload_scale=1.5)
    plant = smc.Plant(actual_arm)
    loop = smc.ControlLoop.from_gain_file(gains, cool3)
    period = loop.control_period_s
    q0, _, _ = trajectory.sample(0.0)
    zero = np.zeros(3)
    plant.reset(q0)
    loop.reset(q0, zero)
    settle = round(1.0 / period)

    def one_period(t_plant, q_d, qd_d, qdd_d):
        plant.advance_to(t_plant)
        m = plant.measurement()
        status = loop.step(t_plant, q_d, qd_d, qdd_d, m["position_rad"], m["velocity_rad_s"])
        assert status == "ok"
        plant.set_goal_positions(loop.goal_rad)

    for k in range(settle):
        one_period(k * period, q0, zero, zero)
    positions = []
    for k in range(len(expected["time_s"])):
        t = k * period
        one_period(settle * period + t, *trajectory.sample(t))
        positions.append(plant.position_rad)
    np.testing.assert_array_equal(np.array(positions), expected["position_rad"])


def test_controller_step_in_place(cool3):
    c = smc.make_controller("abnftsmc", cool3, {"lambda1": 3.0}, 0.002)
    assert c.name == "abnftsmc" and c.outputs_torque and c.dof == 3
    assert c.gains["lambda1"] == 3.0
    inp, out = smc.ControlInput(3), smc.ControlOutput(3)
    inp.q[:] = cool3.home_rad
    inp.q_d[:] = cool3.home_rad + 0.01
    c.reset(inp.q, inp.qd)
    c.step(inp, out)
    first = out.torque_nm.copy()
    assert np.all(np.isfinite(first)) and np.any(first != 0)
    # A fresh controller on the same input gives the same torque (the step is deterministic).
    d = smc.make_controller("abnftsmc", cool3, {"lambda1": 3.0}, 0.002)
    d.reset(cool3.home_rad, np.zeros(3))
    out2 = smc.ControlOutput(3)
    d.step(inp, out2)
    np.testing.assert_array_equal(out2.torque_nm, first)
    with pytest.raises(ValueError, match="ControlInput"):
        c.step(smc.ControlInput(2), out)
    for bad in (0, 13):
        with pytest.raises(ValueError, match="expected 1..12"):
            smc.ControlOutput(bad)
        with pytest.raises(ValueError, match="expected 1..12"):
            smc.ControlInput(bad)


def test_kinematic_controller_outputs_goals(cool3):
    c = smc.make_controller("kinematic", cool3)
    assert not c.outputs_torque
    inp, out = smc.ControlInput(3), smc.ControlOutput(3)
    inp.q_d[:] = [0.1, 0.2, 0.3]
    c.reset(np.zeros(3), np.zeros(3))
    c.step(inp, out)
    np.testing.assert_allclose(out.goal_rad, [0.1, 0.2, 0.3])


def test_gain_errors_name_the_gain_and_line(tmp_path, cool3):
    with pytest.raises(smc.GainError) as e:
        smc.make_controller("abnftsmc", cool3, {"lambda1": -1.0})
    assert e.value.gain == "lambda1"
    text = open(ABNFTSMC).read().splitlines()
    line = next(i for i, l in enumerate(text) if l.strip().startswith("lambda1:"))
    text[line] = text[line].split(":")[0] + ": -1.0"
    bad = tmp_path / "bad.gains.yaml"
    bad.write_text("\n".join(l for l in text if not l.startswith("checksum")) + "\n")
    f = smc.load_gain_file(str(bad))
    with pytest.raises(smc.InputError) as e:
        f.check(cool3)
    assert (e.value.source, e.value.line, e.value.field) == (str(bad), line + 1, "gains.lambda1")
    with pytest.raises(smc.InputError) as e:
        smc.controller_from_gain_file(f, cool3)
    assert e.value.line == line + 1


def test_same_message_as_the_command_line(tmp_path, smc_bin, cool3):
    bad = tmp_path / "bad.gains.yaml"
    text = open(ABNFTSMC).read().replace("controller: abnftsmc", "controller: abnftsmcx")
    bad.write_text("".join(l for l in text.splitlines(True) if not l.startswith("checksum:")))
    cli = subprocess.run([smc_bin, "gains", "check", str(bad)], capture_output=True, text=True)
    assert cli.returncode != 0
    with pytest.raises(smc.InputError) as e:
        smc.load_gain_file(str(bad))
    assert f"smc: error: {e.value}" in cli.stderr, cli.stderr
    assert e.value.field == "controller" and e.value.line > 0


def test_gain_file_round_trip(tmp_path, cool3):
    f = smc.GainFile("tdc", smc.default_gains("tdc", cool3), control_period_s=0.004,
                     joint_names=cool3.joint_names, converter_kind="static",
                     provenance={"robot": "cool3"})
    path = tmp_path / "tdc.gains.yaml"
    f.write(str(path))
    back = smc.load_gain_file(str(path))
    assert back.has_checksum and back.controller == "tdc" and back.converter_kind == "static"
    assert back.control_period_s == 0.004
    for name, value in f.gains.items():
        np.testing.assert_array_equal(back.gains[name], value)
    back.check(cool3)
    assert not back.check_inputs(cool3)  # no robot_hash: nothing to check
    names = [g["name"] for g in smc.gain_info("tdc")]
    assert set(f.gains) <= set(names)
    with pytest.raises(smc.InputError):
        smc.parse_gain_file("schema: smc-gains/1\ncontroller: nope\n")


def test_static_converter_inverts_the_servo_model(cool3):
    conv = smc.Converter(cool3, "static")
    q, qd = cool3.home_rad, np.array([0.3, -0.2, 0.1])
    tau = np.array([0.05, -0.1, 0.02])
    r = conv.convert(tau, q, qd, np.zeros(3))
    expected = q + (tau + conv.damping_nm_s_per_rad * qd) / conv.stiffness_nm_per_rad
    tick = 2 * np.pi / 4096
    np.testing.assert_allclose(r["goal_rad"], expected, atol=tick / 2 + 1e-12)
    assert not r["saturated"].any()
    big = conv.convert(np.array([1e3, 0, 0]), q, qd, np.zeros(3))
    assert big["saturated"][0]
