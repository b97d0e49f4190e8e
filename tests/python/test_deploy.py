"""The deployment runtime from Python on a virtual bus in lockstep: a reference computed in
Python every period gives the same run as the C++ example that pushes the same reference
(examples/consumer/stream_reference.cpp), and the runtime as steps gives deploy()'s result."""

import gc
import os
import re
import subprocess

import numpy as np
import pytest

import smc
from conftest import GAINS

ABNFTSMC = str(GAINS / "cool3-abnftsmc.gains.yaml")


def swing(home):
    w = 2 * np.pi * 0.5

    def reference(t_s):
        ramp = min(1.0, t_s)
        q = home + ramp * 0.3 * np.sin(w * t_s)
        qd = np.full_like(home, ramp * 0.3 * w * np.cos(w * t_s))
        qdd = np.full_like(home, -ramp * 0.3 * w * w * np.sin(w * t_s))
        return q, qd, qdd

    return reference


def test_streamed_reference_matches_the_cpp_example(cool3):
    example = os.environ.get("SMC_STREAM_REFERENCE")
    if not example:
        pytest.fail("SMC_STREAM_REFERENCE must name the example's binary (ctest sets it)")
    out = subprocess.run([example, ABNFTSMC, "cool3"], capture_output=True, text=True, check=True)
    m = re.search(r"(\d+) periods, RMS error ([0-9.]+) mrad", out.stdout)
    assert m, out.stdout
    gains = smc.load_gain_file(ABNFTSMC)
    summary, log = smc.deploy(gains, cool3, bus=smc.VirtualBus(cool3), duration_s=4.0,
                              reference=swing(cool3.home_rad))
    assert summary["completed"], summary["stop_message"]
    assert summary["periods"] == int(m.group(1))
    assert 1e3 * summary["rms_error_rad"] == pytest.approx(float(m.group(2)), abs=5e-7)
    assert len(log) == summary["periods"]


def test_runtime_steps_are_deploy(cool3):
    gains = smc.load_gain_file(ABNFTSMC)
    expected, _ = smc.deploy(gains, cool3, bus=smc.VirtualBus(cool3), duration_s=1.0)
    rt = smc.Runtime(gains, cool3, bus=smc.VirtualBus(cool3), duration_s=1.0)
    rt.start()
    steps = 0
    while rt.step():
        steps += 1
    summary, log = rt.finish()
    assert summary["completed"]
    assert summary["rms_error_rad"] == expected["rms_error_rad"]
    assert summary["periods"] == expected["periods"]
    assert rt.total_periods >= summary["periods"]


def test_deploy_checks_before_the_bus(cool3):
    gains = smc.load_gain_file(ABNFTSMC)
    with pytest.raises(smc.InputError) as e:
        smc.deploy(gains, cool3, bus=smc.VirtualBus(cool3), frequencies_hz=[-1.0])
    assert "frequencies" in str(e.value)
    with pytest.raises(smc.InputError):
        smc.deploy(gains, cool3)  # neither a port nor a bus
    bus = smc.VirtualBus(cool3)
    smc.deploy(gains, cool3, bus=bus, duration_s=0.2)
    with pytest.raises(smc.InputError, match="already"):
        smc.deploy(gains, cool3, bus=bus, duration_s=0.2)


def test_reference_callback_error_stops_safely(cool3):
    gains = smc.load_gain_file(ABNFTSMC)
    bus = smc.VirtualBus(cool3)
    calls = []

    def bad(t_s):
        calls.append(t_s)
        if len(calls) > 50:
            raise RuntimeError("sensor gone")
        return cool3.home_rad, np.zeros(3), np.zeros(3)

    with pytest.raises(RuntimeError, match="sensor gone"):
        smc.deploy(gains, cool3, bus=bus, duration_s=2.0, reference=bad)
    packets = bus.stats()["packets_by_instruction"]
    assert packets["sync_write"] == packets["sync_read"] + 1 > 50  # it ran, then held


def test_stop_is_the_completed_runs(cool3):
    bus = smc.VirtualBus(cool3)
    summary, _ = smc.deploy(smc.load_gain_file(ABNFTSMC), cool3, bus=bus, duration_s=0.2)
    packets = bus.stats()["packets_by_instruction"]
    assert packets["sync_write"] == packets["sync_read"] + 1
    assert summary["shutdown"].startswith("holding; watchdog disarmed, acknowledged")


def test_runtime_keeps_what_it_refers_to_and_runs_once():
    """Temporaries for the gain file and the robot (the runtime refers to them: it keeps its
    own copies); a second start, or a step after the end, is refused; finish is idempotent."""
    rt = smc.Runtime(smc.load_gain_file(ABNFTSMC), smc.load_robot("cool3"),
                     bus=smc.VirtualBus(smc.load_robot("cool3")), duration_s=0.3)
    gc.collect()
    rt.start()
    with pytest.raises(RuntimeError, match="already started"):
        rt.start()
    while rt.step():
        pass
    first = rt.finish()
    assert first[0]["completed"]
    assert rt.finish() is first
    with pytest.raises(RuntimeError, match="over"):
        rt.step()


def test_bad_reference_values_stop_safely_and_name_the_value(cool3):
    gains = smc.load_gain_file(ABNFTSMC)
    bus = smc.VirtualBus(cool3)
    calls = []

    def short(t_s):
        calls.append(t_s)
        q = cool3.home_rad if len(calls) < 20 else cool3.home_rad[:2]
        return q, np.zeros(3), np.zeros(3)

    with pytest.raises(ValueError, match="reference q_rad: 2 values, expected 3"):
        smc.deploy(gains, cool3, bus=bus, duration_s=2.0, reference=short)
    packets = bus.stats()["packets_by_instruction"]
    # Every period reads, then writes goals; the stop writes the hold goals once more: as in a
    # run that completes (test_stop_is_the_completed_runs).
    assert packets["sync_write"] == packets["sync_read"] + 1 > 10


def test_runtime_options_name_the_argument(cool3):
    gains = smc.load_gain_file(ABNFTSMC)
    with pytest.raises(smc.InputError) as e:
        smc.Runtime(gains, cool3, bus=smc.VirtualBus(cool3), timeout_budget=0)
    assert e.value.source == "timeout_budget"
