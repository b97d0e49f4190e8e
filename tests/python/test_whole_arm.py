"""The whole-arm fit from Python: the same per-joint identifications as `smc identify
--whole-arm` on the same logs (an `smc excite` design and steps, simulated by `smc simulate`:
the chain of tests/identify/whole_arm_cli.sh), a few iterations."""

import json

import numpy as np
import pytest

import smc
from conftest import run_cli


@pytest.mark.parametrize("ticks,reading_noise", [("staircase", 0.0), ("none", 0.0),
                                                  ("staircase", 0.0001), ("staircase", "fit")])
def test_same_fit_as_the_command_line(tmp_path, smc_bin, ticks, reading_noise):
    design, train, steps = tmp_path / "design.csv", tmp_path / "train.csv", tmp_path / "steps.csv"
    run_cli(smc_bin, "excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 2, "--torque-off", "2:2.3", "--out", design, "--quiet")
    common = ["--robot", "cool3", "--position-noise", 0.0005, "--quiet"]
    run_cli(smc_bin, "simulate", *common, "--trajectory", design, "--torque-off", "2:2.3",
            "--out", train)
    run_cli(smc_bin, "simulate", *common, "--trajectory", "steps", "--duration", 3, "--hold", 0.6,
            "--amplitude", 0.3, "--seed", 2, "--out", steps)
    run_cli(smc_bin, "identify", "--robot", "cool3", "--whole-arm", "--iterations", 3,
            "--ticks", ticks, "--reading-noise", reading_noise, "--logs", train, "--holdout", steps, "--out", tmp_path / "cli",
            "--json", tmp_path / "cli.json", "--quiet")
    robot = smc.load_robot("cool3")
    # "fit" is the default: that case leaves the argument out.
    noise = {} if reading_noise == "fit" else {"reading_noise_rad": reading_noise}
    r = smc.identify_whole_arm(robot, [str(train)], holdout=[str(steps)], max_iterations=3,
                               ticks=ticks, **noise)
    assert [f.joint for f in r.files] == robot.joint_names
    for f in r.files:
        cli = smc.read_identification_file(str(tmp_path / "cli" / f"{f.joint}.identification.yaml"))
        assert f.logs_hash == cli.logs_hash
        for a, b in zip(f.parameters, cli.parameters):
            assert a["name"] == b["name"]
            assert a["value"] == pytest.approx(b["value"], rel=1e-5), (f.joint, a["name"])
            assert a["stddev"] == pytest.approx(b["stddev"], rel=1e-4, abs=1e-12), (f.joint, a["name"])
    cli_summary = json.loads((tmp_path / "cli.json").read_text())
    assert r.summary["iterations"] == cli_summary["iterations"]
    assert r.summary["ticks"] == cli_summary["ticks"] == ticks
    if reading_noise == "fit":  # fitted: the same value, within the bounds (0.05 to 1 tick)
        tick = 2 * np.pi / 4096
        assert r.summary["reading_noise_fitted"] and cli_summary["reading_noise_fitted"]
        assert r.summary["reading_noise_rad"] == pytest.approx(cli_summary["reading_noise_rad"],
                                                               rel=1e-6)
        assert 0.05 * tick <= r.summary["reading_noise_rad"] <= tick
        assert r.summary["reading_noise_stddev_rad"] > 0
    else:
        assert r.summary["reading_noise_rad"] == cli_summary["reading_noise_rad"] == reading_noise
        assert "reading_noise_fitted" not in r.summary
    assert r.summary["read_delay_s"] == pytest.approx(cli_summary["read_delay_s"], rel=1e-9)
    # What 4 s leave weakly determined, the same in both, each beyond its bound.
    weak = r.summary["weakly_determined"]
    assert [w["name"] for w in weak] == [w["name"] for w in cli_summary["weakly_determined"]]
    assert weak and all(w["over_bound"] > 1 and w["stddev"] > 0 for w in weak)
    assert "schema: smc-whole-arm/1" in r.summary_yaml
    assert "identifiability" in r.text
    held = r.traces[1]
    assert held["model_rad"].shape == held["measured_rad"].shape == (len(held["time_s"]), 3)
    np.testing.assert_allclose(np.mean(np.abs(held["model_rad"] - held["measured_rad"]), axis=0),
                               held["mae_rad"], rtol=1e-9)


def test_an_unknown_tick_model_is_refused():
    with pytest.raises(smc.InputError) as e:
        smc.identify_whole_arm(smc.load_robot("cool3"), [], ticks="whole")
    assert e.value.source == "ticks"  # as the other arguments (source: the argument)
    assert "expected staircase, goals or none" in str(e.value)


def test_a_negative_reading_noise_is_refused():
    with pytest.raises(smc.InputError) as e:
        smc.identify_whole_arm(smc.load_robot("cool3"), [], reading_noise_rad=-0.001)
    assert e.value.source == "reading_noise_rad"
    assert "-0.001: expected a noise in 0..0.1 [rad] or 'fit'" in str(e.value)
    with pytest.raises(smc.InputError) as e:
        smc.identify_whole_arm(smc.load_robot("cool3"), [], reading_noise_rad="auto")
    assert e.value.source == "reading_noise_rad"
    assert "'auto': expected a noise in 0..0.1 [rad] or 'fit'" in str(e.value)
    with pytest.raises(smc.InputError) as e:  # a number as a number, not as its text
        smc.identify_whole_arm(smc.load_robot("cool3"), [], reading_noise_rad="0.001")
    assert e.value.source == "reading_noise_rad"
    with pytest.raises(smc.InputError) as e:  # not taken for 0 or 1 rad
        smc.identify_whole_arm(smc.load_robot("cool3"), [], reading_noise_rad=False)
    assert e.value.source == "reading_noise_rad" and "a bool" in str(e.value)


def short_log_with_a_fall(tmp_path, smc_bin):
    """A 4 s design of cool3 with 0.3 s of torque off, simulated: a quick whole-arm log."""
    design, train = tmp_path / "design.csv", tmp_path / "train.csv"
    run_cli(smc_bin, "excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 2, "--torque-off", "2:2.3", "--out", design, "--quiet")
    run_cli(smc_bin, "simulate", "--robot", "cool3", "--position-noise", 0.0005, "--quiet",
            "--trajectory", design, "--torque-off", "2:2.3", "--out", train)
    return train


def assert_same_deviations(result, cli_out):
    """Every parameter's stddev in `result`'s files as in the command line's files in cli_out."""
    for f in result.files:
        cli = smc.read_identification_file(str(cli_out / f"{f.joint}.identification.yaml"))
        for a, b in zip(f.parameters, cli.parameters):
            assert a["stddev"] == pytest.approx(b["stddev"], rel=1e-4, abs=1e-12), (f.joint, a["name"])


def cli_and_python(tmp_path, smc_bin, train, cli_options, name="cli", **options):
    """The same whole-arm fit of cool3 by the command line (`cli_options` and the iterations of
    `options`, into tmp_path/name and tmp_path/name.json) and by Python (`options`): Python's
    result and the command line's JSON summary."""
    run_cli(smc_bin, "identify", "--robot", "cool3", "--whole-arm", "--iterations",
            options["max_iterations"], *cli_options, "--logs", train, "--out", tmp_path / name,
            "--json", tmp_path / f"{name}.json", "--quiet")
    r = smc.identify_whole_arm(smc.load_robot("cool3"), [str(train)], **options)
    return r, json.loads((tmp_path / f"{name}.json").read_text())


def test_the_bootstrap_gives_the_command_lines_deviations(tmp_path, smc_bin):
    train = short_log_with_a_fall(tmp_path, smc_bin)
    r, cli_summary = cli_and_python(tmp_path, smc_bin, train, ["--bootstrap", 2],
                                    max_iterations=3, bootstrap=2)
    assert r.summary["bootstrap_replicas"] == cli_summary["bootstrap_replicas"] == 2
    assert "deviations from 2 bootstrap replicas" in r.text
    assert_same_deviations(r, tmp_path / "cli")
    # Each replica's estimates: the same rows (their fit times aside) from both.
    cli_rows = (tmp_path / "cli" / "bootstrap-replicas.csv").read_text().splitlines()
    rows = r.bootstrap_replicas_csv.splitlines()
    assert len(rows) == len(cli_rows) == 3 and rows[0] == cli_rows[0]
    time_column = rows[0].split(",").index("fit_time_s")
    for a, b in zip(rows[1:], cli_rows[1:]):
        a, b = a.split(","), b.split(",")
        del a[time_column], b[time_column]
        assert [float(x) for x in a] == pytest.approx([float(x) for x in b], rel=1e-6, abs=1e-12)
    with pytest.raises(smc.InputError) as e:
        smc.identify_whole_arm(smc.load_robot("cool3"), [str(train)], function_tolerance=0.0)
    assert e.value.source == "function_tolerance" and "expected 1e-12..0.01" in str(e.value)
    with pytest.raises(smc.InputError) as e:
        smc.identify_whole_arm(smc.load_robot("cool3"), [str(train)], bootstrap=1)
    assert e.value.source == "bootstrap" and "expected 0 (none) or 2..200" in str(e.value)


def test_the_deviation_window_gives_the_command_lines_deviations(tmp_path, smc_bin):
    train = short_log_with_a_fall(tmp_path, smc_bin)
    r, cli_summary = cli_and_python(tmp_path, smc_bin, train,
                                    ["--simulated-deviations", 0, "--deviation-window", 1],
                                    max_iterations=2, deviation_window_s=1.0,
                                    simulated_deviations=0)
    robot = smc.load_robot("cool3")
    assert r.summary["deviation_window_s"] == pytest.approx(1.0, rel=1e-12)
    assert cli_summary["deviation_window_s"] == pytest.approx(1.0, rel=1e-12)
    assert "leverage-adjusted sandwich over 1 s windows" in r.text
    assert_same_deviations(r, tmp_path / "cli")
    # The default window's deviations are another's.
    d = smc.identify_whole_arm(robot, [str(train)], max_iterations=2, simulated_deviations=0)
    assert d.summary["deviation_window_s"] == pytest.approx(0.5, rel=1e-12)
    assert d.files[0].parameters[0]["stddev"] != pytest.approx(r.files[0].parameters[0]["stddev"],
                                                               rel=1e-3)


def test_simulated_deviations_give_the_command_lines_deviations(tmp_path, smc_bin):
    train = short_log_with_a_fall(tmp_path, smc_bin)
    r, cli_summary = cli_and_python(tmp_path, smc_bin, train, ["--simulated-deviations", 8],
                                    max_iterations=2, simulated_deviations=8)
    assert r.summary["simulated_deviation_replicas"] == cli_summary["simulated_deviation_replicas"] == 8
    assert "deviation_window_s" not in cli_summary
    # The residuals are the noise's: the replicas' are about as large, and they are kept.
    assert r.summary["simulated_residual_rms_rad"] == cli_summary["simulated_residual_rms_rad"]
    assert 0.67 < cli_summary["residual_rms_rad"] / cli_summary["simulated_residual_rms_rad"] < 1.5
    assert r.summary["simulated_covariance_inflation"] == cli_summary["simulated_covariance_inflation"]
    assert cli_summary["covariance_inflation"] <= 1.2 * cli_summary["simulated_covariance_inflation"]
    assert "simulated_deviations_declined" not in cli_summary
    assert "deviations from 8 simulated replicas" in r.text
    assert_same_deviations(r, tmp_path / "cli")
    # 64 replicas unless told otherwise, on the command line as in Python.
    d, default_summary = cli_and_python(tmp_path, smc_bin, train, [], name="default",
                                        max_iterations=2)
    assert "simulated_deviations_declined" not in d.summary, d.summary["simulated_declined_because"]
    assert d.summary["simulated_deviation_replicas"] == 64
    assert default_summary["simulated_deviation_replicas"] == 64
    assert_same_deviations(d, tmp_path / "default")
    for bad in (1, -1, 10001):
        with pytest.raises(smc.InputError) as e:
            smc.identify_whole_arm(smc.load_robot("cool3"), [str(train)], simulated_deviations=bad)
        assert e.value.source == "simulated_deviations"
        assert "expected 0 (none) or 2..10000" in str(e.value)


def test_a_deviation_window_out_of_range_is_refused():
    for bad in (0.0, -1.0, float("nan"), 61.0):
        with pytest.raises(smc.InputError) as e:
            smc.identify_whole_arm(smc.load_robot("cool3"), [], deviation_window_s=bad)
        assert e.value.source == "deviation_window_s"
        assert "expected a window in 0.005..60 [s]" in str(e.value)
