#!/usr/bin/env python3
"""Pinocchio's kinematics and dynamics of URDF chains, recorded as the oracle of
runtime/tests/robot_pinocchio.rs.

For each URDF file and tip link, the chain from the root link to the tip is Pinocchio's
model of the file with every joint off that path locked at position zero
(`buildReducedModel`), the same chain imp builds. At a few joint states (rest, then
pseudo-random states within each joint's range, velocities up to 2.5 per second) it
records the tip pose, the 6 x n Jacobian at the tip (linear rows first, world axes),
the joint-space inertia M, C(q, qd) qd and the gravity torque at g = 9.81 m/s^2 along
-z. Pinocchio reads the whole URDF itself, visuals included (it needs no meshes to do
so), so this is independent of imp's reader.

Usage (Pinocchio from PyPI: `pip install pin`):

    scripts/urdf_oracle.py OUT.json FILE.urdf:TIP [FILE.urdf:TIP ...]
    scripts/urdf_oracle.py --leaves OUT_DIR FILE.urdf ...   # every leaf link of each file

The shipped record is runtime/tests/fixtures/urdf/pinocchio.json, made by
`scripts/urdf_oracle.py runtime/tests/fixtures/urdf/pinocchio.json` with the pairs
listed in FIXTURE_PAIRS below (run from the repository root).
"""

import json
import os
import random
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

FIXTURE_PAIRS = [
    ("runtime/tests/fixtures/urdf/romeo_laas_small.urdf", "l_wrist"),
    ("runtime/tests/fixtures/urdf/romeo_laas_small.urdf", "r_sole"),
    ("runtime/tests/fixtures/urdf/romeo_laas_small.urdf", "gaze"),
    ("runtime/tests/fixtures/urdf/romeo_laas_small.urdf", "l_gripper"),
    ("runtime/tests/fixtures/urdf/ur5_robot.urdf", "tool0"),
    ("runtime/tests/fixtures/urdf/human.urdf", "left_hand"),
    ("runtime/tests/fixtures/urdf/double_pendulum.urdf", "link2"),
]

MOVABLE = ("revolute", "continuous", "prismatic")


def path_joints(file, tip):
    """The movable joints from the root link to `tip`, root first, and their types."""
    root = ET.parse(file).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    joints = []
    link = tip
    while link in by_child:
        joint = by_child[link]
        if joint.get("type") in MOVABLE:
            joints.append((joint.get("name"), joint.get("type")))
        link = joint.find("parent").get("link")
    return list(reversed(joints))


def record(file, tip, seed):
    full = pin.buildModelFromUrdf(file)
    on_path = {name for name, _ in path_joints(file, tip)}
    lock = [
        full.getJointId(name)
        for name in full.names[1:]
        if name not in on_path
    ]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    data = model.createData()
    frame = model.getFrameId(tip, pin.FrameType.BODY)
    names = list(model.names[1:])
    kinds = dict(path_joints(file, tip))
    rng = random.Random(seed)

    def configuration(angles):
        # Continuous joints are (cos, sin) in Pinocchio's configuration.
        q = pin.neutral(model)
        for i, name in enumerate(names):
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 2:
                q[joint.idx_q] = np.cos(angles[i])
                q[joint.idx_q + 1] = np.sin(angles[i])
            else:
                q[joint.idx_q] = angles[i]
        return q

    states = [([0.0] * len(names), [0.0] * len(names))]
    for _ in range(3):
        q = []
        for name in names:
            joint_id = model.getJointId(name)
            joint = model.joints[joint_id]
            default = 0.5 if kinds[name] == "prismatic" else 3.0
            lower, upper = -default, default
            if kinds[name] != "continuous":
                lower = max(lower, model.lowerPositionLimit[joint.idx_q])
                upper = min(upper, model.upperPositionLimit[joint.idx_q])
                if lower == 0.0 and upper == 0.0:
                    lower, upper = -default, default
            q.append(lower + (upper - lower) * rng.random())
        qd = [5.0 * rng.random() - 2.5 for _ in names]
        states.append((q, qd))

    out = []
    for angles, speeds in states:
        q = configuration(angles)
        v = np.array(speeds)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        jacobian = pin.computeFrameJacobian(
            model, data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, q)
        nonlinear = pin.nonLinearEffects(model, data, q, v)
        out.append(
            {
                "q": angles,
                "qd": speeds,
                "position": placement.translation.tolist(),
                "rotation": placement.rotation.tolist(),
                "jacobian": jacobian.tolist(),
                "mass_matrix": mass.tolist(),
                "coriolis": (nonlinear - gravity).tolist(),
                "gravity": gravity.tolist(),
            }
        )
    return {
        "file": os.path.basename(file),
        "tip": tip,
        "joints": names,
        "pinocchio": pin.__version__,
        "states": out,
    }


def main(argv):
    if argv[:1] == ["--leaves"]:
        out_dir, files = argv[1], argv[2:]
        os.makedirs(out_dir, exist_ok=True)
        for file in files:
            root = ET.parse(file).getroot()
            parents = {j.find("parent").get("link") for j in root.findall("joint")}
            leaves = [l.get("name") for l in root.findall("link") if l.get("name") not in parents]
            records = []
            for tip in leaves:
                if not path_joints(file, tip):
                    continue
                try:
                    records.append(record(file, tip, seed=len(records)))
                except Exception as error:  # report and go on with the next tip
                    print(f"{file}:{tip}: {error}", file=sys.stderr)
            # Two packages may ship files of one name (anymal.urdf): keep the package's.
            package = os.path.basename(os.path.dirname(os.path.dirname(os.path.abspath(file))))
            name = package + "-" + os.path.splitext(os.path.basename(file))[0]
            with open(os.path.join(out_dir, name + ".json"), "w") as f:
                json.dump({"path": os.path.abspath(file), "records": records}, f)
        return
    out = argv[0]
    pairs = [tuple(a.rsplit(":", 1)) for a in argv[1:]] or FIXTURE_PAIRS
    records = [record(file, tip, seed=i) for i, (file, tip) in enumerate(pairs)]
    with open(out, "w") as f:
        json.dump({"records": records}, f, indent=None)
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
