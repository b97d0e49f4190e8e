"""Ctrl-C from Python: a tuning run stops between evaluations with its checkpoint kept and no
gain file written; a deployment stops safely and says so."""

import os
import signal
import subprocess
import sys
import time

from conftest import GAINS, SOURCE_DIR

TUNE = """
import smc
smc.tune({batch!r}, {out!r}, job="cool3-abnftsmc", threads=1)
"""

DEPLOY = """
import smc
robot = smc.load_robot("cool3")
gains = smc.load_gain_file({gains!r})
bus = smc.VirtualBus(robot)
try:
    with smc.Runtime(gains, robot, bus=bus, duration_s=600.0) as rt:
        rt.start()
        print("started", flush=True)
        while rt.step():
            pass
except KeyboardInterrupt:
    print("interrupted", flush=True)
summary, log = rt.finish()  # what leaving the block did
print("completed", summary["completed"], "shutdown", summary["shutdown"], flush=True)
"""


def interrupt_when(proc, ready, timeout_s=120.0):
    start = time.monotonic()
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < timeout_s, "never got ready"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    return proc.communicate(timeout=60)


def test_ctrl_c_stops_tuning_with_its_checkpoint(tmp_path):
    out = tmp_path / "tune"
    script = TUNE.format(batch=str(SOURCE_DIR / "tune" / "batches" / "cool3.yaml"), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=os.environ.copy())

    def two_evaluations():
        files = list(out.glob("*.checkpoint.jsonl")) if out.exists() else []
        return files and len(files[0].read_text().splitlines()) >= 2

    _, err = interrupt_when(proc, two_evaluations)
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err, err
    assert not (out / "cool3-abnftsmc.gains.yaml").exists()
    checkpoint = next(out.glob("*.checkpoint.jsonl")).read_text().splitlines()
    assert len(checkpoint) >= 2 and all(line.endswith("}") for line in checkpoint)


def test_ctrl_c_stops_a_deployment_safely():
    script = DEPLOY.format(gains=str(GAINS / "cool3-abnftsmc.gains.yaml"))
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    lines = []

    def started():
        if not lines:
            lines.append(proc.stdout.readline())
        time.sleep(0.5)  # some periods in
        return True

    out, err = interrupt_when(proc, started)
    assert proc.returncode == 0, err
    # Ctrl-C arrives in the Python loop (between steps) or inside a step (the runtime then ends
    # the run itself): either way the servos were told to stop and acknowledged it.
    assert "completed False" in out, out + err
    assert "acknowledged by servo ID 1, 2, 3" in out, out + err
