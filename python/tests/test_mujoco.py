"""The MuJoCo in-process example: the Panda of examples/panda_reach.imp reaches its target,
and the Panda of examples/panda_down.imp its pose, as `imp run` does on its own plant."""

import importlib.util
import math

import numpy as np
import pytest

import imp_robot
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
    x, _, rate = example.simulate(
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


def test_the_panda_reaches_its_pose_as_imp_run_does():
    """Issue 12's MuJoCo check on the pose example: the hand ends within 1 mm of the
    target and 0.5 deg of pointing down, and where imp's own plant ends to 0.1 mm."""
    example = load_example()
    start = [math.radians(v) for v in [0, -30, 0, -120, 0, 100, 45]]
    target = np.array([0.45, 0.05, 0.45])
    down = [math.pi, 0.0, 0.0]
    lines = []
    x, rotation, _ = example.simulate(
        "examples/panda_down.imp",
        "examples/robots/panda.urdf",
        "panda_hand_tcp",
        start,
        3.0,
        target,
        log=lines.append,
        target_rpy=down,
    )
    report = "\n".join(lines)
    assert float(np.linalg.norm(x - target)) < 1e-3, report
    angle = example.angle_between(example.rpy_matrix(*down), rotation)
    assert angle < 0.5, report
    own = imp_robot.run(imp_robot.compile("examples/panda_down.imp"))
    last = np.array([own.trace[c][-1] for c in ("x", "y", "z")])
    assert float(np.linalg.norm(x - last)) < 1e-4, f"{x} vs imp run {last}\n{report}"
