"""MuJoCo models of the arms imp runs: a URDF made loadable for MuJoCo, or an MJCF file.

MuJoCo's URDF importer opens every mesh a `<visual>` or `<collision>` names, and a
`package://` path (ROS's, which the UR5 and example-robot-data's Panda use) is not a
file it can open: it stops with an error. The dynamics need none of them, so
`urdf_for_mujoco` drops every `<visual>` and `<collision>` element (and the top-level
`<material>`, `<gazebo>` and `<transmission>` elements, which only other tools read)
and adds MuJoCo's `<compiler>` extension that keeps fixed links (the tip) as bodies.
Each link's mass and inertia come from its `<inertial>`, as imp's come from it.
Both `mujoco_client.py` and `mujoco_inprocess.py` load arms through `load_model`, and
measure the tip frame's angle to a target orientation with `rpy_matrix` and
`angle_between`.
"""

import math

import pathlib
import xml.etree.ElementTree as ET

import numpy as np

# What MuJoCo would try to read that the dynamics do not need.
_LINK_GEOMETRY = ("visual", "collision")
_OTHER_TOOLS = ("material", "gazebo", "transmission")


def urdf_for_mujoco(text):
    """URDF text without geometry or other tools' elements, with MuJoCo's extension.

    Links, joints and inertials are kept exactly; the result names no file.
    """
    root = ET.fromstring(text)
    if root.tag != "robot":
        raise ValueError(f"the root element is <{root.tag}>, not <robot>")
    for child in list(root):
        if child.tag in _OTHER_TOOLS or child.tag == "mujoco":
            root.remove(child)
    for link in root.iter("link"):
        for child in list(link):
            if child.tag in _LINK_GEOMETRY:
                link.remove(child)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension, "compiler", {"discardvisual": "true", "fusestatic": "false"}
    )
    # MuJoCo reads the extension wherever it is; first is where people look for it.
    root.remove(extension)
    root.insert(0, extension)
    return ET.tostring(root, encoding="unicode")


def load_model(path, timestep, gravity=None):
    """The MuJoCo model of a URDF or MJCF file, stepping at `timestep` s.

    `gravity` (m/s^2, world frame) replaces MuJoCo's default (0, 0, -9.81) when given.
    """
    import mujoco

    path = str(path)
    if path.endswith(".urdf"):
        model = mujoco.MjModel.from_xml_string(
            urdf_for_mujoco(pathlib.Path(path).read_text())
        )
    else:
        model = mujoco.MjModel.from_xml_path(path)
    model.opt.timestep = timestep
    if gravity is not None:
        model.opt.gravity[:] = gravity
    return model


def rpy_matrix(roll, pitch, yaw):
    """Rz(yaw) Ry(pitch) Rx(roll), URDF's fixed-axis convention and the language's `rpy`."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def angle_between(a, b):
    """The rotation angle of a^T b in degrees: the geodesic distance on SO(3).

    atan2 of the sine (from the skew part) and the cosine (from the trace) keeps its
    precision near zero, where an arccosine of the trace alone loses half the digits.
    """
    r = a.T @ b
    sine = 0.5 * math.hypot(r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    cosine = 0.5 * (np.trace(r) - 1.0)
    return math.degrees(math.atan2(sine, cosine))
