#!/usr/bin/env python3
"""An `imp serve` client with MuJoCo as the plant (protocol imp-serve 2 or 1, docs/protocol.md).

MuJoCo simulates the arm; imp computes the torques. Each control period the client
sends MuJoCo's joint state to `imp serve`, reads one line back, applies `tau` as
generalized forces (`qfrc_applied`) and steps MuJoCo once at the program's `dt`. At
every phase change and at the end it prints the end-point error: the distance from
MuJoCo's tip to `--target` (when given), the angle from MuJoCo's tip frame to
`--target-rpy` (when given), imp's own angle error for each orientation valley (protocol
version 2) and the largest disagreement between the end-point imp's model computed and
the one MuJoCo measured, in position and (version 2) in orientation.

The client asks for protocol version 2 with a client hello as its first line; an imp
that speaks only version 1 answers it with an error line and the client speaks version
1. It sends no `f_int` or `tau_int`: it has no force-torque sensor, and version 2 refuses
a `tau_int` where the task would not read it (E1040).

    pip install mujoco
    cargo build --release
    python examples/clients/mujoco_client.py examples/panda_reach.imp \\
        --model examples/robots/panda.urdf --tip panda_hand_tcp \\
        --start-q 0 -30 0 -120 0 100 45 --degrees --target 0.45 0.20 0.30 --duration 3

For a pose task (examples/panda_down.imp) add `--target-rpy 180 0 0`: roll, pitch and
yaw in degrees, R = Rz(yaw) Ry(pitch) Rx(roll) as in the language's `rpy`.

`--model` is a URDF or an MJCF file. A URDF is loaded with MuJoCo's URDF importer with
static bodies kept (so the tip link exists as a body) and its visual and collision
geometry removed first (`mujoco_model.py`), so meshes behind `package://` paths are
never opened.
Joints MuJoCo has but imp does not control (the Panda's fingers) are held where they
start. MuJoCo's gravity is its default, (0, 0, -9.81) m/s^2;
give `--gravity` when the task's robot declares another. Not run by CI.
"""

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time

import mujoco
import numpy as np

# The sibling module, also when this file is loaded by path (python/tests).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from mujoco_model import angle_between, load_model, rpy_matrix  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", help="the .imp or .ron file to serve")
    parser.add_argument("--model", required=True, help="the arm as URDF or MJCF")
    parser.add_argument("--tip", required=True, help="the body of the end-point")
    parser.add_argument("--start-q", type=float, nargs="+", help="start joint positions")
    parser.add_argument("--degrees", action="store_true", help="--start-q is in degrees")
    parser.add_argument("--target", type=float, nargs="+", help="where the tip should end, m")
    parser.add_argument(
        "--target-rpy",
        type=float,
        nargs=3,
        help="the tip frame's target orientation: roll, pitch, yaw in degrees",
    )
    parser.add_argument("--gravity", type=float, nargs=3, help="m/s^2, world frame")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time, s")
    parser.add_argument("--imp", default="target/release/imp", help="the imp binary")
    args = parser.parse_args()

    imp = subprocess.Popen(
        [args.imp, "serve", args.task],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        bufsize=1,
    )
    hello = json.loads(imp.stdout.readline() or "{}")
    if hello.get("protocol") != "imp-serve" or hello.get("version") != 1:
        sys.exit(f"not an imp-serve server: {hello} (see imp's stderr above)")
    hello = ask_for_version_2(imp, hello)
    dt, space = hello["dt"], hello["space"]
    print(
        f"task `{hello['task']}`: joints {hello['joints']}, dt = {dt} s, phases {hello['phases']},"
        f" protocol {hello['version']}"
        + (f", {hello['rotational']} rotational coordinates" if hello["version"] >= 2 else "")
    )

    model = load_model(args.model, dt, args.gravity)
    data = mujoco.MjData(model)
    # imp's joint order (the hello's) onto MuJoCo's position and velocity addresses.
    served = [model.joint(name) for name in hello["joints"]]
    qadr = [int(j.qposadr[0]) for j in served]
    vadr = [int(j.dofadr[0]) for j in served]
    others = [j for j in range(model.njnt) if j not in {int(s.id) for s in served}]
    if args.start_q:
        start = [math.radians(v) if args.degrees else v for v in args.start_q]
        data.qpos[qadr] = start
    mujoco.mj_forward(model, data)
    held = {j: data.qpos[model.jnt_qposadr[j]].copy() for j in others}
    tip = model.body(args.tip).id
    target_r = None
    if args.target_rpy:
        target_r = rpy_matrix(*[math.radians(a) for a in args.target_rpy])

    def report(label):
        x = data.xpos[tip][:space]
        line = f"{label}: t = {data.time:.3f} s, tip {np.round(x, 4).tolist()}"
        if args.target:
            line += f", error to target {np.linalg.norm(x - np.array(args.target)) * 1e3:.3g} mm"
        if target_r is not None:
            angle = angle_between(target_r, data.xmat[tip].reshape(3, 3))
            line += f", angle to target {angle:.3g} deg"
        # imp's angle error of each orientation valley, on its model (version 2).
        for valley, angle in angle_errors.items():
            line += f", imp's angle error of `{valley}` {math.degrees(angle):.3g} deg"
        line += f", largest |x_imp - x_mujoco| {worst * 1e3:.3g} mm"
        if hello["version"] >= 2:
            line += f", largest angle between imp's and MuJoCo's tip frames {worst_angle:.3g} deg"
        print(line)

    worst = 0.0
    worst_angle = 0.0
    angle_errors = {}
    steps = round(args.duration / dt)
    started = time.perf_counter()
    for _ in range(steps):
        # Joints imp does not serve are held where they started.
        for j, q0 in held.items():
            data.qpos[model.jnt_qposadr[j]] = q0
            data.qvel[model.jnt_dofadr[j]] = 0.0
        # The first half of a step computes the kinematics at the current state,
        # the second integrates under the torque: imp's tick sits between them.
        mujoco.mj_step1(model, data)
        state = {
            "t": data.time,
            "q": data.qpos[qadr].tolist(),
            "qd": data.qvel[vadr].tolist(),
        }
        imp.stdin.write(json.dumps(state, allow_nan=False) + "\n")
        answer = json.loads(imp.stdout.readline())
        if "error" in answer:
            print(f"imp refused line {answer['line']}: {answer['error']}: {answer['message']}")
        else:
            x_mujoco = data.xpos[tip][:space]
            worst = max(worst, float(np.linalg.norm(np.array(answer["x"]) - x_mujoco)))
            if "orientation" in answer:
                # Version 2: the tip frame on imp's model against MuJoCo's.
                r_imp = quaternion_matrix(answer["orientation"])
                worst_angle = max(worst_angle, angle_between(r_imp, data.xmat[tip].reshape(3, 3)))
                angle_errors = {e["valley"]: e["angle"] for e in answer["orientation_errors"]}
            for event in answer["events"]:
                if event["event"] == "phase":
                    report(f"phase `{event['from']}` ended by its {event['by']}")
                elif event["event"] == "done":
                    report(f"last phase `{event['phase']}` ended by its {event['by']}")
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[vadr] = answer["tau"]
        mujoco.mj_step2(model, data)
    rate = steps / (time.perf_counter() - started)
    report("end")
    print(f"{steps} ticks at {rate:.0f} ticks per wall second ({rate * dt:.1f} x real time)")
    imp.stdin.close()
    sys.exit(imp.wait())


def ask_for_version_2(imp, hello):
    """Sends the client hello asking for protocol version 2 and returns the hello to
    speak by: imp's answer, or the version-1 hello when imp answers with an error line
    (an imp older than version 2, or `imp serve --protocol 1`)."""
    imp.stdin.write(json.dumps({"protocol": "imp-serve", "version": 2}) + "\n")
    imp.stdin.flush()
    answer = json.loads(imp.stdout.readline() or "{}")
    if answer.get("protocol") == "imp-serve" and answer.get("version") == 2:
        return answer
    if "error" not in answer:
        sys.exit(f"not an answer to the client hello: {answer}")
    return hello


def quaternion_matrix(wxyz):
    """The rotation matrix of a unit quaternion [w, x, y, z]."""
    w, x, y, z = wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


if __name__ == "__main__":
    main()
