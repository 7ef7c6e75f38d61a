"""The MuJoCo in-process example: the Panda of examples/panda_reach.imp reaches its target."""

import importlib.util
import math

import numpy as np
import pytest

from conftest import ROOT

mujoco = pytest.importorskip("mujoco")


def load_example():
    path = ROOT / "examples" / "clients" / "mujoco_inprocess.py"
    spec = importlib.util.spec_from_file_location("mujoco_inprocess", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_panda_reaches_its_target_within_a_millimetre():
    example = load_example()
    start = [math.radians(v) for v in [0, -30, 0, -120, 0, 100, 45]]
    target = np.array([0.45, 0.20, 0.30])
    lines = []
    x, rate = example.simulate(
        "examples/panda_reach.imp",
        "examples/robots/panda.urdf",
        "panda_hand_tcp",
        start,
        3.0,
        target,
        log=lines.append,
    )
    error = float(np.linalg.norm(x - target))
    assert error < 1e-3, f"{error * 1e3:.3f} mm\n" + "\n".join(lines)
    assert rate > 0
    assert lines[-2].startswith("end: t = 3.000 s")
