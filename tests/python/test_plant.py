"""The simulated arm from Python: smc.simulate gives the same log as `smc simulate` (to the
last digit), a Plant stepped from Python follows its goals, and with the servos off and no
friction it conserves the energy the Eigen dynamics compute (Bullet against Eigen)."""

import numpy as np
import pytest

import smc
from conftest import run_cli


def test_simulate_matches_the_command_line(tmp_path, smc_bin, cool3):
    out = tmp_path / "cli.csv"
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", "chirp", "--duration", 2,
            "--position-noise", 0.001, "--seed", 7, "--out", out, "--quiet")
    cli = smc.read_log(str(out))
    trajectory = smc.excitation(cool3, "chirp", duration_s=2.0)
    log, summary = smc.simulate(cool3, trajectory,
                                options=smc.PlantOptions(position_noise_rad=0.001, seed=7))
    assert len(log) == len(cli) > 300
    for channel in ("time_s", "goal_rad", "position_rad", "velocity_rad_s", "duty"):
        np.testing.assert_array_equal(getattr(log, channel), getattr(cli, channel), err_msg=channel)
    assert summary["joints"][1]["name"] == "shoulder"
    error = log.position_rad[1:] - log.goal_rad[:-1]
    assert summary["rms_goal_error_rad"] == pytest.approx(np.sqrt(np.mean(error ** 2)), rel=1e-9)


def test_torque_off_for_some_joints_matches_the_command_line(tmp_path, smc_bin, cool3):
    # (start, end, [joints]) is `--torque-off START:END:JOINT,...`: the base alone, then the arm.
    out = tmp_path / "cli.csv"
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", "multisine", "--duration", 3,
            "--torque-off", "0.5:1.5:base_yaw", "--torque-off", "2:2.1", "--out", out, "--quiet")
    cli = smc.read_log(str(out))
    log, _ = smc.simulate(cool3, smc.excitation(cool3, "multisine", duration_s=3.0),
                          torque_off_s=[(0.5, 1.5, ["base_yaw"]), (2.0, 2.1)])
    np.testing.assert_array_equal(log.position_rad, cli.position_rad)
    np.testing.assert_array_equal(log.torque_enable, cli.torque_enable)
    t = log.time_s
    base_off = (t >= 0.5) & (t < 1.5)
    all_off = (t >= 2.0) & (t < 2.1)
    np.testing.assert_array_equal(log.torque_enable[:, 0], np.where(base_off | all_off, 0.0, 1.0))
    np.testing.assert_array_equal(log.torque_enable[:, 1], np.where(all_off, 0.0, 1.0))
    with pytest.raises(smc.InputError, match="torque_off_s.*no joint 'wrist'"):
        smc.simulate(cool3, smc.excitation(cool3, "multisine", duration_s=3.0),
                     torque_off_s=[(0.5, 1.5, ["wrist"])])
    for bad in ([1.0], [(0.5, 1.5, [])], [(0.5,)], [("a", 1.0)], [(0.5, 1.5, [3])]):
        with pytest.raises(smc.InputError, match="torque_off_s"):
            smc.simulate(cool3, smc.excitation(cool3, "multisine", duration_s=3.0),
                         torque_off_s=bad)


def test_torque_on_blend_matches_the_command_line(tmp_path, smc_bin, cool3):
    # torque_on_blend_s is `--torque-on-blend S`: after the base's interval its goals start where
    # it was read and reach the trajectory's S later; the log records the goals written.
    out = tmp_path / "cli.csv"
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", "multisine", "--duration", 3,
            "--torque-off", "0.5:1.5:base_yaw", "--torque-on-blend", 0.3, "--out", out, "--quiet")
    cli = smc.read_log(str(out))
    trajectory = smc.excitation(cool3, "multisine", duration_s=3.0)
    log, _ = smc.simulate(cool3, trajectory, torque_off_s=[(0.5, 1.5, ["base_yaw"])],
                          torque_on_blend_s=0.3)
    snap, _ = smc.simulate(cool3, trajectory, torque_off_s=[(0.5, 1.5, ["base_yaw"])])
    np.testing.assert_array_equal(log.goal_rad, cli.goal_rad)
    np.testing.assert_array_equal(log.position_rad, cli.position_rad)
    on = 300  # 1.5 s, the base's torque on again
    assert log.goal_rad[on, 0] == log.position_rad[on, 0]
    assert log.goal_rad[on, 0] != snap.goal_rad[on, 0]
    np.testing.assert_array_equal(log.goal_rad[on + 60:], snap.goal_rad[on + 60:])
    for bad in (-0.1, float("nan"), 11.0):
        with pytest.raises(smc.InputError, match="torque_on_blend_s"):
            smc.simulate(cool3, trajectory, torque_on_blend_s=bad)


def test_no_quantize_is_the_plants_option(tmp_path, smc_bin, cool3):
    # `smc simulate --no-quantize` runs smc.PlantOptions(quantize=False): readings off the
    # tick grid, where the default's are whole ticks (4096 per turn).
    tick = 2 * np.pi / 4096
    logs = {}
    for name, extra in (("whole", []), ("real", ["--no-quantize"])):
        out = tmp_path / f"{name}.csv"
        run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", "chirp", "--duration", 1,
                *extra, "--out", out, "--quiet")
        logs[name] = smc.read_log(str(out))
    off_grid = lambda q: np.max(np.abs(q / tick - np.round(q / tick)))
    assert off_grid(logs["whole"].position_rad) < 1e-6
    assert off_grid(logs["real"].position_rad) > 0.1
    log, _ = smc.simulate(cool3, smc.excitation(cool3, "chirp", duration_s=1.0),
                          options=smc.PlantOptions(quantize=False))
    np.testing.assert_array_equal(log.position_rad, logs["real"].position_rad)


def test_log_round_trip(tmp_path, cool3):
    log, _ = smc.simulate(cool3, smc.excitation(cool3, duration_s=0.5))
    path = tmp_path / "log.csv"
    log.write_csv(str(path))
    back = smc.read_log(str(path))
    np.testing.assert_array_equal(back.position_rad, log.position_rad)
    assert back.metadata["kp.shoulder"] == log.metadata["kp.shoulder"]
    again = smc.ServoLog.from_arrays(log.time_s, log.joint_names, log.goal_rad, log.position_rad,
                                     velocity_rad_s=log.velocity_rad_s, metadata=log.metadata)
    np.testing.assert_array_equal(again.goal_rad, log.goal_rad)
    with pytest.raises(ValueError, match=r"goal_rad: shape \(3, 3\), expected"):
        smc.ServoLog.from_arrays(log.time_s, log.joint_names, np.zeros((3, 3)), log.position_rad)


def test_plant_follows_goals(cool3):
    p = smc.Plant(cool3)
    p.reset(cool3.home_rad)
    goal = cool3.home_rad + np.array([0.2, -0.1, 0.15])
    p.set_goal_positions(goal)
    p.advance_to(2.0)
    assert p.time_s == pytest.approx(2.0, abs=p.physics_step_s)
    m = p.measurement()
    # At rest SPEC eq. (4) holds gravity: K_s (goal − q) = G(q), so q = goal − G(q) / K_s, up
    # to the dry friction's band (static friction / K_s) and a tick.
    q = m["position_rad"]
    at_rest = goal - cool3.gravity_torque_nm(q) / cool3.stiffness_nm_per_rad
    band = 0.12 / cool3.stiffness_nm_per_rad + 2 * np.pi / 4096
    assert np.all(np.abs(q - at_rest) <= band)
    assert np.max(np.abs(q - goal)) > 2 * band[1]  # gravity shows: the check means something
    assert m["sample_time_s"] == pytest.approx(p.time_s - 0.002, abs=1e-9)


def test_energy_conserved_without_servos_and_friction(cool3):
    options = smc.PlantOptions(servos_enabled=False, friction_enabled=False, quantize=False,
                               substeps_per_tick=4)
    p = smc.Plant(cool3, options)
    q0 = np.array([0.0, 0.9, 0.4])
    p.reset(q0, np.array([1.0, 0.0, 0.0]))

    def energy():
        return (cool3.kinetic_energy_j(p.position_rad, p.velocity_rad_s)
                + cool3.potential_energy_j(p.position_rad))

    e0 = energy()
    swing = 0.0
    for k in range(1, 11):
        p.advance_to(0.1 * k)
        swing = max(swing, abs(cool3.potential_energy_j(p.position_rad) - cool3.potential_energy_j(q0)))
        assert energy() == pytest.approx(e0, abs=1e-4 * swing + 1e-9)
    assert swing > 0.01  # it moved: the check means something


def test_plant_options_are_checked(cool3):
    with pytest.raises(ValueError, match="bus_latency_s"):
        smc.PlantOptions(bus_latency_s=2.0)
    with pytest.raises(smc.InputError, match="integrator"):
        smc.PlantOptions(integrator="rk4")
    with pytest.raises(smc.InputError) as e:
        smc.simulate(cool3, smc.excitation(cool3), sample_period_s=0.0)
    assert e.value.source == "sample_period_s"


def test_encoder_offset_matches_the_command_line(tmp_path, smc_bin, cool3):
    # `--encoder-offset shoulder=0.02` is PlantOptions.encoder_offset_rad, one value per joint;
    # the arm starts where its encoders read the first goal, and a wrong count is refused
    # naming the field when the plant is built.
    out = tmp_path / "cli.csv"
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", "chirp", "--duration", 1,
            "--encoder-offset", "shoulder=0.02", "--out", out, "--quiet")
    cli = smc.read_log(str(out))
    options = smc.PlantOptions()
    options.encoder_offset_rad = [0.0, 0.02, 0.0]
    log, _ = smc.simulate(cool3, smc.excitation(cool3, "chirp", duration_s=1.0), options=options)
    np.testing.assert_array_equal(log.position_rad, cli.position_rad)
    plain, _ = smc.simulate(cool3, smc.excitation(cool3, "chirp", duration_s=1.0))
    assert np.max(np.abs(log.position_rad[:, 1] - plain.position_rad[:, 1])) > 1e-3
    bad = smc.PlantOptions()
    bad.encoder_offset_rad = [0.02]
    with pytest.raises(ValueError, match="encoder_offset_rad"):
        smc.simulate(cool3, smc.excitation(cool3, "chirp", duration_s=1.0), options=bad)
