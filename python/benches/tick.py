"""The cost of one `Controller.tick` from Python, minus the Rust tick alone.

Both are measured in the same process on the same states: `ticks` joint states
drawn around the task's start (q = q0 + 0.2 u, qd = 0.5 u, u uniform in [-1, 1)
per joint, seeded), so consecutive ticks never share q and the robot workspace's
state-keyed caches cannot serve them. Each round runs one fresh controller ticked
from Python (`tick(t, q[i], qd[i])`, numpy rows in, a numpy torque out) and one
fresh controller ticked in a loop inside Rust (`Controller._tick_loop`), in
alternating order; medians over the rounds are printed per tick, and their
difference is the overhead of the Python boundary (argument conversion, the
call, the returned array).

    .venv/bin/python python/benches/tick.py [--task examples/panda_reach.imp]
        [--ticks 20000] [--rounds 15]

Build the wheel in release first (BENCHMARKS.md).
"""

import argparse
import statistics
import time

import numpy as np

import imp_robot as imp


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", action="append", help="task files (default: two examples)")
    parser.add_argument("--ticks", type=int, default=20000)
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    tasks = args.task or ["examples/bearing_insertion.imp", "examples/panda_reach.imp"]

    for task in tasks:
        program = imp.compile(task)
        probe = imp.Controller(program)
        n, dt = len(probe.joint_names), probe.dt
        rng = np.random.default_rng(7)
        q0 = np.asarray(program.start_q)
        t = np.arange(args.ticks) * dt
        q = q0 + 0.2 * rng.uniform(-1.0, 1.0, (args.ticks, n))
        qd = 0.5 * rng.uniform(-1.0, 1.0, (args.ticks, n))
        python_ns, rust_ns = [], []
        for r in range(args.rounds):
            order = ("python", "rust") if r % 2 == 0 else ("rust", "python")
            for which in order:
                controller = imp.Controller(program)
                if which == "rust":
                    rust_ns.append(controller._tick_loop(t, q, qd) / args.ticks)
                else:
                    tick = controller.tick
                    began = time.perf_counter_ns()
                    for i in range(args.ticks):
                        tick(t[i], q[i], qd[i])
                    python_ns.append((time.perf_counter_ns() - began) / args.ticks)
        py, rs = statistics.median(python_ns), statistics.median(rust_ns)
        print(
            f"{task}: {n} joints, {args.ticks} ticks x {args.rounds} rounds; per tick: "
            f"Controller.tick from Python {py / 1e3:.3f} us (fastest {min(python_ns) / 1e3:.3f}), "
            f"Rust loop {rs / 1e3:.3f} us (fastest {min(rust_ns) / 1e3:.3f}), "
            f"overhead {(py - rs) / 1e3:.3f} us (fastest-to-fastest {(min(python_ns) - min(rust_ns)) / 1e3:.3f})"
        )


if __name__ == "__main__":
    main()
