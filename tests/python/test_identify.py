"""Identification from Python: the same fit as `smc identify` on the shipped XL330 logs (same
parameters, deviations and per-log MAE), from paths or from ServoLog objects, with the GIL
released (a Python thread runs while it fits), progress callbacks, and errors that name
the file, line and column."""

import os
import threading
import time

import numpy as np
import pytest

import smc
from conftest import XL330, run_cli

TRAIN = [str(XL330 / f"2026-01-15_10h28m{s}.json") for s in ("10", "17", "42")]
HOLDOUT = [str(XL330 / "2026-01-15_10h29m14.json")]
OPTIONS = dict(model="load-dependent", segments_s=[0.0])


@pytest.fixture(scope="module")
def python_fit():
    return smc.identify(TRAIN, holdout=HOLDOUT, **OPTIONS)


def test_same_fit_as_the_command_line(tmp_path, smc_bin, python_fit):
    run_cli(smc_bin, "identify", "--model", "load-dependent", "--segment", 0, "--logs", *TRAIN,
            "--holdout", *HOLDOUT, "--out", tmp_path, "--quiet")
    cli = smc.read_identification_file(str(tmp_path / "identification.yaml"))
    py = python_fit.file
    assert py.model == cli.model == "load-dependent"
    assert py.logs_hash == cli.logs_hash
    assert [p["name"] for p in py.parameters] == [p["name"] for p in cli.parameters]
    for a, b in zip(py.parameters, cli.parameters):
        # The file keeps 6 significant digits (docs/formats.md); the fit itself is the same.
        assert a["value"] == pytest.approx(b["value"], rel=1e-5), a["name"]
        assert a["stddev"] == pytest.approx(b["stddev"], rel=1e-4, abs=1e-12), a["name"]
        assert a["at_bound"] == b["at_bound"]
    for a, b in zip(py.logs, cli.logs):
        assert (a["name"], a["role"]) == (b["name"], b["role"])
        assert a["mae_rad"] == pytest.approx(b["mae_rad"], rel=1e-5)
    assert py.cv_scheme == cli.cv_scheme == "leave-one-gain-out" or py.cv_scheme == cli.cv_scheme
    assert py.holdout_mae_rad == pytest.approx(cli.holdout_mae_rad, rel=1e-5)
    # The written file reads back equal.
    py.write(str(tmp_path / "py.yaml"))
    assert smc.read_identification_file(str(tmp_path / "py.yaml")) == smc.parse_identification_file(
        py.to_yaml())


def test_servo_log_objects_give_the_same_fit(python_fit):
    logs = [smc.read_log(p) for p in TRAIN]
    r = smc.identify(logs, holdout=[smc.read_log(p) for p in HOLDOUT], **OPTIONS)
    for a, b in zip(r.file.parameters, python_fit.file.parameters):
        assert a["value"] == b["value"], a["name"]
    assert [l["name"] for l in r.file.logs] == ["logs0", "logs1", "logs2", "holdout0"]
    assert r.summary["model"] == "load-dependent"
    assert r.candidates[0]["chosen"]


def test_arrays_give_the_same_fit(python_fit):
    """A log made from numpy arrays (as a user's own recorder would give them)."""
    def from_arrays(path):
        log = smc.read_log(path)
        channels = {name: getattr(log, name) for name in
                    ("velocity_rad_s", "duty", "supply_voltage_v", "torque_enable")
                    if getattr(log, name).shape[0] == len(log)}  # the ones the log has
        return smc.ServoLog.from_arrays(log.time_s, log.joint_names, log.goal_rad, log.position_rad,
                                        metadata=log.metadata, **channels)
    r = smc.identify([from_arrays(p) for p in TRAIN], holdout=[from_arrays(p) for p in HOLDOUT],
                     **OPTIONS)
    for a, b in zip(r.file.parameters, python_fit.file.parameters):
        assert a["value"] == b["value"], a["name"]


def test_rollout_scores_as_the_file_says(python_fit):
    """The rollout is the free simulation the file's per-log MAE was computed from."""
    for log, scored in zip(TRAIN + HOLDOUT, python_fit.file.logs):
        r = python_fit.rollout(log)
        assert r["model_rad"].shape == r["measured_rad"].shape == r["time_s"].shape
        mae = np.mean(np.abs(r["model_rad"] - r["measured_rad"]))
        assert mae == pytest.approx(scored["mae_rad"], rel=1e-6), scored["name"]
        inside = np.mean((r["lower_rad"] <= r["measured_rad"]) & (r["measured_rad"] <= r["upper_rad"]))
        assert inside > 0.5  # the band is about the model, not a line on it


def test_gil_is_released_while_fitting():
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    t = threading.Thread(target=count)
    t.start()
    start = time.monotonic()
    try:
        smc.identify(TRAIN[:2], **OPTIONS)
    finally:
        done.set()
        t.join()
    elapsed = time.monotonic() - start
    during = [x for x in ticks if start < x < start + elapsed]
    # Held, the GIL would let the thread tick only before and after the fit (no callback here):
    # a tick or two in `elapsed`. Released, it ticks every 5 ms; a tenth of that leaves room
    # for a busy machine (ctest runs two tests at once on two cores).
    assert elapsed > 0.2 and len(during) > 0.1 * elapsed / 0.005


def test_progress_callback_and_its_exception():
    seen = []
    smc.identify(TRAIN[:2], progress=seen.append, **OPTIONS)
    assert [d["done"] for d in seen] == [False, True]
    assert seen[1]["train_mae_rad"] > 0

    class Stop(Exception):
        pass

    def stop(d):
        raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        smc.identify(TRAIN[:2], progress=stop, **OPTIONS)


def test_malformed_log_names_file_line_and_column(tmp_path, cool3):
    log, _ = smc.simulate(smc.load_robot("pendulum1"), smc.excitation(smc.load_robot("pendulum1"),
                                                                      duration_s=0.5))
    path = tmp_path / "bad.csv"
    lines = log.to_csv().splitlines()
    header = next(i for i, l in enumerate(lines) if not l.startswith("#"))
    cells = lines[header + 5].split(",")
    cells[1] = "nan?"
    lines[header + 5] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(smc.InputError) as e:
        smc.identify([str(path)])
    assert e.value.source == str(path)
    assert e.value.line == header + 6
    assert e.value.field == lines[header].split(",")[1]


def test_bad_options_name_the_argument():
    with pytest.raises(smc.InputError) as e:
        smc.identify(TRAIN, model="nope")
    assert e.value.source == "model"
    with pytest.raises(smc.InputError) as e:
        smc.identify(TRAIN, holdout=[TRAIN[0]])
    assert "twice" in str(e.value)
    # One file under two names, as the command line refuses it.
    alias = str(XL330) + "/./" + os.path.basename(TRAIN[0])
    with pytest.raises(smc.InputError, match="is the same file as") as e:
        smc.identify(TRAIN, holdout=[alias])
    assert e.value.source == "holdout"
    with pytest.raises(smc.InputError):
        smc.identify([])
    with pytest.raises(smc.InputError, match="a list of logs, not one path"):
        smc.identify(TRAIN[0])
    log = smc.read_log(TRAIN[0])
    with pytest.raises(smc.InputError, match="the same ServoLog is given twice"):
        smc.identify([log], holdout=[log])
