"""The excitation design from Python: the same goal trajectory as `smc excite` with the same
options (byte for byte), its progress callback, and refusals that name the argument."""

import numpy as np
import pytest

import smc
from conftest import run_cli

OPTIONS = dict(duration_s=4.0, base_frequency_hz=0.25, harmonics=3, candidates=2, seed=3)


def test_same_design_as_the_command_line(tmp_path, smc_bin):
    out = tmp_path / "cli.csv"
    run_cli(smc_bin, "excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 2, "--seed", 3, "--torque-off", "2:2.3",
            "--out", out, "--quiet")
    calls = []
    d = smc.design_excitation(smc.load_robot("cool3"), torque_off_s=[(2.0, 2.3)],
                              progress=lambda i, n, ld: calls.append((i, n, ld)), **OPTIONS)
    assert d.to_csv() == out.read_text()
    d.write(str(tmp_path / "py.csv"))
    assert (tmp_path / "py.csv").read_text() == out.read_text()
    assert [c[:2] for c in calls] == [(0, 2), (1, 2)]
    assert [c[2] for c in calls] == pytest.approx(d.candidate_log_det)
    assert d.log_det == max(d.candidate_log_det) == d.candidate_log_det[d.chosen]
    assert d.joints == ["base_yaw", "shoulder", "elbow"]
    assert d.goal_rad.shape == (len(d.time_s), 3)
    # Joint j of n on harmonics j + 1, j + 1 + n, ...: no two joints share a frequency.
    freqs = [f for fj in d.frequencies_hz for f in fj]
    assert len(set(np.round(freqs, 9))) == len(freqs) == 9
    # Within 0.8 of the room from home to the nearer joint limit, and at most 0.6 rad.
    robot = smc.load_robot("cool3")
    for j, name in enumerate(d.joints):
        home, lo, hi = robot.home_rad[j], robot.lower_rad[j], robot.upper_rad[j]
        excursion = np.max(np.abs(d.goal_rad[:, j] - home))
        assert excursion == pytest.approx(d.amplitude_rad[j], rel=1e-9), name
        assert excursion <= min(0.6, 0.8 * min(home - lo, hi - home)) + 1e-9, name
        assert np.all(d.goal_rad[:, j] > lo) and np.all(d.goal_rad[:, j] < hi), name


@pytest.mark.parametrize("argument,value", [("candidates", 0), ("duration_s", -1.0),
                                            ("harmonics", 0), ("ramp_s", 3.0),
                                            ("torque_off_s", [(3.0, 2.0)]),
                                            # the design's own check: 20 harmonics of 1 Hz per
                                            # joint reach 60 Hz, above its limit
                                            ("harmonics", 20)])
def test_bad_options_name_the_argument(argument, value):
    options = {**OPTIONS, argument: value}
    if argument == "harmonics" and value == 20:
        options["base_frequency_hz"] = 1.0
    with pytest.raises(smc.InputError) as e:
        smc.design_excitation(smc.load_robot("cool3"), **options)
    assert e.value.source == argument
    assert "--" not in str(e.value)


def test_a_raising_callback_stops_the_design():
    def stop(i, n, log_det):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        smc.design_excitation(smc.load_robot("cool3"), progress=stop, **OPTIONS)


def test_coasts_are_the_command_lines(tmp_path, smc_bin):
    # `coast=` is `--coast`: the same intervals as the ones `smc excite` prints for smc record
    # (and ['auto'] coasts cool3's base yaw, the joint gravity never loads).
    import subprocess
    args = ["excite", "--robot", "cool3", "--duration", 12, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 1, "--coast", "base_yaw", "--coasts", 3,
            "--coast-duration", 0.4, "--out", tmp_path / "goals.csv"]
    out = subprocess.run([str(smc_bin)] + [str(a) for a in args], capture_output=True, text=True,
                         check=True).stdout
    printed = [a for a in out.split("--torque-off ")[1:]]
    d = smc.design_excitation(smc.load_robot("cool3"), duration_s=12.0, base_frequency_hz=0.25,
                              harmonics=3, candidates=1, coast=["auto"], coasts=3, coast_s=0.4)
    assert len(d.coasts) == 3
    assert [p.split()[0].rstrip("`") for p in printed] == [
        f"{a:g}:{b:g}:{j[0]}" for a, b, j in d.coasts]
    with pytest.raises(smc.InputError, match="coast"):
        smc.design_excitation(smc.load_robot("cool3"), coast=["wrist"], **OPTIONS)
    with pytest.raises(smc.InputError, match="name the joints to coast"):
        smc.design_excitation(smc.load_robot("planar2"), coast=["auto"], **OPTIONS)


def test_worst_deviation_criterion_is_the_command_lines(tmp_path, smc_bin):
    # criterion="worst-deviation" is `--criterion worst-deviation`, byte for byte; the same draws
    # ranked otherwise, the kept one the smallest worst deviation; the predictions it prints.
    import subprocess
    out = tmp_path / "cli.csv"
    args = ["excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 3, "--seed", 3, "--torque-off", "2:2.3",
            "--criterion", "worst-deviation", "--noise", 0.001, "--out", out]
    printed = subprocess.run([str(smc_bin)] + [str(a) for a in args], capture_output=True,
                             text=True, check=True).stdout
    options = {**OPTIONS, "candidates": 3}
    d = smc.design_excitation(smc.load_robot("cool3"), torque_off_s=[(2.0, 2.3)],
                              criterion="worst-deviation", **options)
    assert d.to_csv() == out.read_text()
    ranks = list(zip(d.candidate_uninformed, d.candidate_worst_deviation))
    assert d.chosen == ranks.index(min(ranks))  # fewer uninformed first
    worst = d.worst_parameter
    rel = d.predicted_deviation_per_rad[worst] / abs(d.design_values[worst])
    assert rel == pytest.approx(d.candidate_worst_deviation[d.chosen], rel=1e-12)
    assert f"worst-informed: {worst}, ±{100 * 0.001 * rel:.2f}%" in printed
    with pytest.raises(smc.InputError) as e:
        smc.design_excitation(smc.load_robot("cool3"), criterion="a-optimal", **OPTIONS)
    assert e.value.source == "criterion"


def test_whole_arm_information_of_logs(tmp_path, smc_bin):
    # The logs' own information, before any fit: a simulated design with its fall informs every
    # servo parameter; twice the same log gives 1/sqrt(2); a log without torque off leaves k_t,
    # R and b not informed (inf), as physics says.
    goals = tmp_path / "goals.csv"
    run_cli(smc_bin, "excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 1, "--out", goals, "--quiet")
    for name, off in (("off", ["--torque-off", "2:2.3"]), ("on", [])):
        run_cli(smc_bin, "simulate", "--robot", "cool3", "--trajectory", goals,
                "--out", tmp_path / f"{name}.csv", "--quiet", *off)
    robot = smc.load_robot("cool3")
    one = smc.whole_arm_information(robot, [str(tmp_path / "off.csv")])
    (tmp_path / "again.csv").write_bytes((tmp_path / "off.csv").read_bytes())
    two = smc.whole_arm_information(robot, [str(tmp_path / "off.csv"), str(tmp_path / "again.csv")])
    assert one["parameters"] == 23 and one["uninformed_parameters"] == 0
    assert one["values"]["payload.mass_kg"] == pytest.approx(0.2)
    for k, v in one["deviation_per_rad"].items():
        assert np.isfinite(v) and v > 0, k
        assert two["deviation_per_rad"][k] * np.sqrt(2) == pytest.approx(v, rel=1e-6), k
    on = smc.whole_arm_information(robot, [str(tmp_path / "on.csv")])
    assert on["uninformed_parameters"] == 9
    assert np.isinf(on["deviation_per_rad"]["elbow.viscous_nm_s_per_rad"])
    assert np.isfinite(on["deviation_per_rad"]["elbow.armature_kg_m2"])
    with pytest.raises(smc.InputError):
        smc.whole_arm_information(robot, [str(tmp_path / "missing.csv")])


def test_given_logs_are_the_command_lines(tmp_path, smc_bin):
    # A sequence of designs: the first's simulated log given to the second, from the command line
    # (--simulated-log, --given) and from Python (simulated_log, given=) alike, byte for byte;
    # the fall in the given log informs what the torque-on design alone cannot.
    first, sim = tmp_path / "first.csv", tmp_path / "first.sim.csv"
    run_cli(smc_bin, "excite", "--robot", "cool3", "--duration", 4, "--base-frequency", 0.25,
            "--harmonics", 3, "--candidates", 1, "--torque-off", "2:2.3", "--out", first,
            "--simulated-log", sim, "--quiet")
    robot = smc.load_robot("cool3")
    d1 = smc.design_excitation(robot, torque_off_s=[(2.0, 2.3)], **{**OPTIONS, "candidates": 1,
                                                                    "seed": 1})
    assert d1.to_csv() == first.read_text()
    assert d1.simulated_log.to_csv() == sim.read_text()
    import subprocess
    second = tmp_path / "second.csv"
    printed = subprocess.run(
        [str(a) for a in (smc_bin, "excite", "--robot", "cool3", "--duration", 4,
                          "--base-frequency", 0.25, "--harmonics", 3, "--candidates", 2,
                          "--seed", 3, "--given", sim, "--out", second)],
        capture_output=True, text=True, check=True).stderr
    from_path = smc.design_excitation(robot, given=[str(sim)], **OPTIONS)
    # The command line scored with the given log (its candidates' ln det are Python's).
    for i, ld in enumerate(from_path.candidate_log_det):
        assert f"candidate {i + 1}/2: ln det {ld:.2f}," in printed, printed
    from_log = smc.design_excitation(robot, given=[d1.simulated_log], **OPTIONS)
    assert from_path.to_csv() == second.read_text()
    assert from_log.candidate_log_det == pytest.approx(from_path.candidate_log_det, rel=1e-9)
    alone = smc.design_excitation(robot, **OPTIONS)
    assert alone.candidate_uninformed[alone.chosen] == 9
    assert from_path.candidate_uninformed == [0, 0]
    for a, g in zip(alone.candidate_log_det, from_path.candidate_log_det):
        assert g > a
    # Once each: a log given twice would count twice.
    for twice in ([d1.simulated_log, d1.simulated_log], [str(sim), str(sim)], str(sim)):
        with pytest.raises(smc.InputError) as e:
            smc.design_excitation(robot, given=twice, **OPTIONS)
        assert e.value.source == "given"
