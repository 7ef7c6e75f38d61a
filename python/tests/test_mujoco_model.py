"""Arms for MuJoCo: URDFs whose meshes are behind `package://` paths load (the UR5)."""

import importlib.util
import xml.etree.ElementTree as ET

import pytest

from conftest import ROOT

FIXTURES = ROOT / "runtime" / "tests" / "fixtures" / "urdf"


def load_module():
    path = ROOT / "examples" / "clients" / "mujoco_model.py"
    spec = importlib.util.spec_from_file_location("mujoco_model", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_geometry_is_removed_and_dynamics_kept():
    text = (FIXTURES / "ur5_robot.urdf").read_text()
    assert "package://" in text
    stripped = load_module().urdf_for_mujoco(text)
    assert "package://" not in stripped
    before, after = ET.fromstring(text), ET.fromstring(stripped)
    assert not after.findall(".//visual") and not after.findall(".//collision")
    assert not after.findall("gazebo") and not after.findall("transmission")
    # Every link, joint and inertial number survives unchanged.
    for tag in ("link", "joint"):
        assert [e.get("name") for e in before.findall(tag)] == [
            e.get("name") for e in after.findall(tag)
        ]
    inertials = lambda root: [
        (e.find("mass").get("value"), sorted(e.find("inertia").attrib.items()))
        for e in root.iter("inertial")
    ]
    assert inertials(before) == inertials(after)
    compiler = after.find("mujoco/compiler")
    assert compiler.get("fusestatic") == "false"


def test_a_file_that_is_not_a_robot_is_refused():
    with pytest.raises(ValueError, match="not <robot>"):
        load_module().urdf_for_mujoco("<sdf/>")


def test_mujoco_loads_arms_with_package_meshes_and_their_masses():
    # (Romeo's file loads in imp but not in MuJoCo, which refuses one of its link
    # inertias as not positive definite: a property of the file, not of its meshes.)
    mujoco = pytest.importorskip("mujoco")
    module = load_module()
    for file, tip in [("ur5_robot.urdf", "tool0"), ("double_pendulum.urdf", "link2")]:
        path = FIXTURES / file
        model = module.load_model(path, 0.001)
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tip) >= 0
        root = ET.fromstring(path.read_text())
        total = sum(float(e.find("mass").get("value")) for e in root.iter("inertial"))
        assert abs(sum(model.body_mass) - total) < 1e-9 * total, file


def test_rpy_is_fixed_axis_roll_then_pitch_then_yaw():
    import math

    import numpy as np

    module = load_module()
    # Yaw alone turns x onto y; roll alone turns y onto z; pitch alone turns z onto x.
    assert np.allclose(module.rpy_matrix(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(module.rpy_matrix(math.pi / 2, 0, 0) @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(module.rpy_matrix(0, math.pi / 2, 0) @ [0, 0, 1], [1, 0, 0])
    # Roll is applied first: Rz(90°) Rx(90°) takes y to z (roll) and z stays z (yaw).
    assert np.allclose(module.rpy_matrix(math.pi / 2, 0, math.pi / 2) @ [0, 1, 0], [0, 0, 1])


def test_the_angle_between_frames_is_the_geodesic_distance():
    import math

    module = load_module()
    down = module.rpy_matrix(math.pi, 0, 0)
    for degrees in (1e-9, 1e-3, 10.0, 90.0, 179.0):
        turned = down @ module.rpy_matrix(0, 0, math.radians(degrees))
        assert math.isclose(module.angle_between(down, turned), degrees, rel_tol=1e-6)
