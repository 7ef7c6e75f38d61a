"""MuJoCo models of the arms imp runs: a URDF made loadable for MuJoCo, or an MJCF file.

MuJoCo's URDF importer opens every mesh a `<visual>` or `<collision>` names, and a
`package://` path (ROS's, which the UR5 and example-robot-data's Panda use) is not a
file it can open: it stops with an error. The dynamics need none of them, so
`urdf_for_mujoco` drops every `<visual>` and `<collision>` element (and the top-level
`<material>`, `<gazebo>` and `<transmission>` elements, which only other tools read)
and adds MuJoCo's `<compiler>` extension that keeps fixed links (the tip) as bodies.
Each link's mass and inertia come from its `<inertial>`, as imp's come from it.
Both `mujoco_client.py` and `mujoco_inprocess.py` load arms through `load_model`.
"""

import pathlib
import xml.etree.ElementTree as ET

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
