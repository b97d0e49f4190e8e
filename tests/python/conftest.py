"""Shared fixtures of the smc Python tests (run by ctest: tests/CMakeLists.txt sets PYTHONPATH
to the build tree's package, SMC_BIN to the command line, SMC_SOURCE_DIR to the checkout)."""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

import smc

SOURCE_DIR = pathlib.Path(os.environ.get("SMC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
XL330 = SOURCE_DIR / "datasets" / "xl330-pendulum" / "processed"
GAINS = SOURCE_DIR / "tune" / "gains"


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


@pytest.fixture(scope="session")
def smc_bin():
    path = os.environ.get("SMC_BIN")
    if not path or not os.path.exists(path):
        pytest.fail("SMC_BIN must name the smc command line (ctest sets it)")
    return path


def run_cli(smc_bin, *args):
    """Runs the command line; fails the test with its stderr when it fails."""
    r = subprocess.run([smc_bin, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"smc {' '.join(map(str, args))}: {r.stderr}"
    return r


def read_csv_columns(path):
    """A CSV (with '# key: value' metadata lines) as {column: float array}."""
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    reader = csv.reader(rows)
    header = next(reader)
    data = np.array([[float(v) for v in row] for row in reader])
    return {name: data[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def cool3():
    return smc.load_robot("cool3")
