"""Tuning from Python: smc.tune writes the gain file `smc tune` writes for the same batch (the
same gains and costs; only the provenance's tool and date differ), reports each evaluation,
and a run stopped from its callback resumes from its checkpoint."""

import pytest

import smc
from conftest import SOURCE_DIR, run_cli

QUICK = str(SOURCE_DIR / "tune" / "batches" / "quick.yaml")


def test_same_gains_as_the_command_line(tmp_path, smc_bin):
    run_cli(smc_bin, "tune", "--batch", QUICK, "--out", tmp_path / "cli", "--quiet")
    seen = []
    summary = smc.tune(QUICK, str(tmp_path / "py"), progress=seen.append)
    cli = smc.load_gain_file(str(tmp_path / "cli" / "quick.gains.yaml"))
    py = smc.load_gain_file(str(tmp_path / "py" / "quick.gains.yaml"))
    assert py.gains.keys() == cli.gains.keys()
    for name in cli.gains:
        assert py.gains[name] == pytest.approx(cli.gains[name], rel=0, abs=0), name
    for key in ("tuning_cost", "fingerprint", "robot", "evaluations"):
        if key in cli.provenance:
            assert py.provenance[key] == cli.provenance[key], key
    job = summary["jobs"][0]
    assert job["name"] == "quick"
    assert job["tuned_cost"] <= job["default_cost"]
    assert [d["evaluation"] for d in seen] == list(range(1, len(seen) + 1))
    assert seen[-1]["best_cost"] == pytest.approx(job["tuned_cost"])


def test_stopped_run_resumes_from_its_checkpoint(tmp_path):
    class Stop(Exception):
        pass

    def stop_after_five(d):
        if d["evaluation"] == 5:
            raise Stop()

    with pytest.raises(Stop):
        smc.tune(QUICK, str(tmp_path), progress=stop_after_five)
    assert not (tmp_path / "quick.gains.yaml").exists()  # nothing half done
    seen = []
    smc.tune(QUICK, str(tmp_path), progress=seen.append)
    assert sum(d["from_checkpoint"] for d in seen) >= 5
    assert (tmp_path / "quick.gains.yaml").exists()


def test_batch_errors():
    with pytest.raises(smc.InputError) as e:
        smc.tune("/nonexistent/batch.yaml")
    assert "/nonexistent/batch.yaml" in str(e.value)
    with pytest.raises(smc.InputError) as e:
        smc.tune(QUICK, job="nope")
    assert e.value.source == "job"
    assert smc.batch_jobs(QUICK)[0]["controller"] == "abnftsmc"
