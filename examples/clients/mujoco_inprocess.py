#!/usr/bin/env python3
"""MuJoCo as the plant and imp's controller in the same process (the `imp_robot` package).

The loop of `mujoco_client.py` without a subprocess or a wire format: each control
period MuJoCo's joint state goes to `imp_robot.Controller.tick` (the runtime's
Session, the implementation `imp serve` runs), the torque comes back as a numpy array
and is applied as generalized forces, and MuJoCo steps once at the program's `dt`.
Prints the end-point's distance to `--target` (and its frame's angle to `--target-rpy`)
at every phase change and at the end, and the loop's wall-clock rate.

    python examples/clients/mujoco_inprocess.py examples/panda_reach.imp \\
        --model examples/robots/panda.urdf --tip panda_hand_tcp \\
        --start-q 0 -30 0 -120 0 100 45 --degrees --target 0.45 0.20 0.30 --duration 3

Needs `pip install mujoco` and the imp_robot wheel (README, "Python").
"""

import argparse
import math
import pathlib
import sys
import time

import mujoco
import numpy as np

# The sibling module, also when this file is loaded by path (python/tests).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from mujoco_model import angle_between, load_model, rpy_matrix  # noqa: E402

import imp_robot


def simulate(
    task,
    model_path,
    tip,
    start_q,
    duration,
    target=None,
    gravity=None,
    log=print,
    target_rpy=None,
):
    """Runs the closed loop; returns (final tip position, final tip rotation matrix,
    wall-clock ticks per second). `target_rpy` is roll, pitch, yaw in radians."""
    controller = imp_robot.Controller(task)
    dt, space = controller.dt, controller.space
    model = load_model(model_path, dt, gravity)
    data = mujoco.MjData(model)
    # imp's joint order onto MuJoCo's position and velocity addresses.
    served = [model.joint(name) for name in controller.joint_names]
    qadr = np.array([int(j.qposadr[0]) for j in served])
    vadr = np.array([int(j.dofadr[0]) for j in served])
    others = [j for j in range(model.njnt) if j not in {int(s.id) for s in served}]
    if start_q is not None:
        data.qpos[qadr] = start_q
    mujoco.mj_forward(model, data)
    held = {j: data.qpos[model.jnt_qposadr[j]].copy() for j in others}
    tip_id = model.body(tip).id
    target_r = rpy_matrix(*target_rpy) if target_rpy is not None else None

    def report(label):
        x = data.xpos[tip_id][:space]
        line = f"{label}: t = {data.time:.3f} s, tip {np.round(x, 4).tolist()}"
        if target is not None:
            line += f", error to target {np.linalg.norm(x - np.asarray(target)) * 1e3:.3g} mm"
        if target_r is not None:
            angle = angle_between(target_r, data.xmat[tip_id].reshape(3, 3))
            line += f", angle to target {angle:.3g} deg"
        log(line)

    steps = round(duration / dt)
    started = time.perf_counter()
    for _ in range(steps):
        # Joints imp does not control (the Panda's fingers) are held where they start.
        for j, q0 in held.items():
            data.qpos[model.jnt_qposadr[j]] = q0
            data.qvel[model.jnt_dofadr[j]] = 0.0
        # Kinematics at the current state, imp's tick, then integration under its torque.
        mujoco.mj_step1(model, data)
        tau = controller.tick(data.time, data.qpos[qadr], data.qvel[vadr])
        for event in controller.events:
            if event["kind"] == "phase_change":
                report(f"phase `{event['from']}` ended by its {event['by']}")
            else:
                report(f"last phase `{event['phase']}` ended by its {event['by']}")
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[vadr] = tau
        mujoco.mj_step2(model, data)
    rate = steps / (time.perf_counter() - started)
    report("end")
    log(f"{steps} ticks at {rate:.0f} ticks per wall second ({rate * dt:.1f} x real time)")
    return data.xpos[tip_id][:space].copy(), data.xmat[tip_id].reshape(3, 3).copy(), rate


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", help="the .imp or .ron file")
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
    args = parser.parse_args()
    start = None
    if args.start_q:
        start = [math.radians(v) if args.degrees else v for v in args.start_q]
    rpy = [math.radians(a) for a in args.target_rpy] if args.target_rpy else None
    simulate(
        args.task,
        args.model,
        args.tip,
        start,
        args.duration,
        args.target,
        args.gravity,
        target_rpy=rpy,
    )


if __name__ == "__main__":
    sys.exit(main())
