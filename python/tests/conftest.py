"""Fixtures of the hydrotherm Python tests: the source tree and the CLI built
beside the module (ctest sets HT_SOURCE_DIR and HT_CLI)."""
import os
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("HT_SOURCE_DIR", os.path.normpath(os.path.join(HERE, "..", "..")))


@pytest.fixture(scope="session")
def source():
    return SOURCE


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("HT_CLI", os.path.join(SOURCE, "build", "hydrotherm"))
    if not os.access(path, os.X_OK):
        pytest.fail("no hydrotherm program at %s (set HT_CLI)" % path)
    return path


def scenario_path(name):
    return os.path.join(SOURCE, "examples", "thesis", name)


def run_cli(cli, *args, check=True):
    r = subprocess.run([cli, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError("%s %s: exit %d\n%s" % (cli, " ".join(args), r.returncode, r.stderr))
    return r
