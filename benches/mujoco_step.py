#!/usr/bin/env python3
"""MuJoCo's `mj_step` on imp's Panda (examples/robots/panda.urdf), for BENCHMARKS.md.

The arm is the URDF imp loads, with the fingers fixed to the hand (imp lumps them the
same way), contacts off (the URDF has no geometry), gravity on, timestep 1 ms. The
integrator is chosen on the command line so that the comparison with imp's plant is
like with like (`rk4` with `--limits`: imp's plant since fb1a07d, RK4 with the torque
held and joint stops; `euler`: MuJoCo's semi-implicit Euler, imp's plant before it).
Each sample resets the arm to one of 16 seeded states around imp's benchmark start
(q = q0 + 0.1 u, qd = 0.3 u, as runtime/benches/common/states.rs), applies a constant
joint torque and times 100 steps in one `mj_step(m, d, nstep=100)` call, so the Python
binding's per-call overhead is paid once per 100 steps. Prints the median per step.

Not part of CI. Set up once, in a local virtual environment:

    python3 -m venv benches/.venv && benches/.venv/bin/pip install mujoco
    benches/.venv/bin/python benches/mujoco_step.py --integrator euler [--limits]

Instruction count of one mj_step (repeatable under load):

    valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect=mj_step \
        benches/.venv/bin/python benches/mujoco_step.py --count 1000
"""

import argparse
import os
import re
import statistics
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
URDF = os.path.join(HERE, "..", "examples", "robots", "panda.urdf")
Q0 = np.array([0.0, -0.5, 0.0, -2.1, 0.0, 1.7, 0.785])


def model(integrator, limits):
    text = open(URDF).read()
    # Fingers fixed to the hand, as imp lumps them.
    text = re.sub(r'(<joint name="panda_finger_joint\d") type="prismatic"', r'\1 type="fixed"', text)
    text = re.sub(r"<mimic[^>]*/>", "", text)
    m = mujoco.MjModel.from_xml_string(text)
    assert m.nv == 7, m.nv
    m.opt.timestep = 1e-3
    m.opt.gravity[:] = (0.0, 0.0, -9.81)
    m.opt.integrator = {
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    }[integrator]
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if not limits:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    return m


def starts():
    rng = np.random.default_rng(2)
    return [(Q0 + 0.1 * rng.uniform(-1, 1, 7), 0.3 * rng.uniform(-1, 1, 7)) for _ in range(16)]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--integrator", choices=["euler", "rk4"], default="euler")
    parser.add_argument("--limits", action="store_true", help="joint limits on")
    parser.add_argument("--samples", type=int, default=400)
    parser.add_argument("--count", type=int, help="run this many single steps, untimed")
    args = parser.parse_args()
    m = model(args.integrator, args.limits)
    d = mujoco.MjData(m)
    torque = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 0.2, 0.7])
    states = starts()
    if args.count:
        for k in range(args.count):
            if k % 100 == 0:
                q, qd = states[(k // 100) % len(states)]
                d.qpos[:], d.qvel[:] = q, qd
                d.qfrc_applied[:] = torque
            mujoco.mj_step(m, d)
        return
    per_step = []
    for k in range(args.samples):
        q, qd = states[k % len(states)]
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = q, qd
        d.qfrc_applied[:] = torque
        start = time.perf_counter_ns()
        mujoco.mj_step(m, d, nstep=100)
        per_step.append((time.perf_counter_ns() - start) / 100.0)
    print(
        f"mj_step Panda ({args.integrator}, limits {'on' if args.limits else 'off'}, "
        f"MuJoCo {mujoco.__version__}): median {statistics.median(per_step):.0f} ns, "
        f"fastest {min(per_step):.0f} ns, {args.samples} samples of 100 steps"
    )


if __name__ == "__main__":
    main()
