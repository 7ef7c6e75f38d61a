"""Shared fixtures of the imp_robot tests: the repository root and the `imp` binary."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    """Run every test from the repository root, where the examples' paths resolve."""
    monkeypatch.chdir(ROOT)


@pytest.fixture(scope="session")
def imp_bin():
    """The `imp` command line the package is compared with (built by `cargo test`)."""
    path = pathlib.Path(os.environ.get("IMP_BIN", ROOT / "target" / "debug" / "imp"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--bin", "imp"], cwd=ROOT, check=True)
    return str(path)


def run_imp(imp_bin, *args, check=True):
    """Runs `imp ARGS…` from the root and returns the completed process."""
    return subprocess.run(
        [imp_bin, *args], cwd=ROOT, capture_output=True, text=True, check=check
    )
