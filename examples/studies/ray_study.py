#!/usr/bin/env python3
"""A robustness study on a Ray cluster: one Ray task per shard, merged into the whole study.

Each task runs `imp_robot.study(..., shard=(k, n))` and returns its partial result as
JSON; `imp_robot.merge` combines them into exactly the report the unsharded study
gives (run i depends on the study seed and i alone).

    python examples/studies/ray_study.py examples/tolerance_gains.imp \\
        --vary "model error mass" -30%..30% --runs 1000 --shards 8

Without `--address` it starts a local Ray instance; `--address auto` joins a running
cluster (every node needs the imp_robot wheel and the task file at the same path).
"""

import argparse
import json

import ray

import imp_robot


@ray.remote
def run_shard(task, vary, runs, seed, duration, k, n):
    """Shard k of n of the study, as the JSON `imp_robot.merge` reads."""
    return imp_robot.study(
        task, vary=vary, runs=runs, seed=seed, duration=duration, shard=(k, n), threads=1
    ).to_json()


def ray_study(task, vary, runs, seed=0, duration=None, shards=4):
    """The report of the study, run as `shards` Ray tasks."""
    source = open(task).read() if str(task).endswith(".imp") else task
    # The task's text travels with the tasks, so workers need no shared file system
    # (a URDF robot's file must still be at its path on every node).
    futures = [
        run_shard.remote(source, vary, runs, seed, duration, k, shards)
        for k in range(1, shards + 1)
    ]
    return imp_robot.merge(ray.get(futures))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task")
    parser.add_argument("--vary", nargs=2, action="append", metavar=("NAME", "RANGE"), default=[])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float)
    parser.add_argument("--shards", type=int, default=4)
    parser.add_argument("--address", help="a Ray cluster to join (default: a local instance)")
    args = parser.parse_args()
    ray.init(address=args.address)
    report = ray_study(args.task, dict(args.vary), args.runs, args.seed, args.duration, args.shards)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
