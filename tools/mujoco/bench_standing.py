#!/usr/bin/env python3
"""MuJoCo reference for `physhsi bench sim --mujoco`: the standing scene of the benchmark run in
MuJoCo on one thread (the G1 of `g1.py`: the shared URDF, physhsi's gains, 5 ms explicit PD
steps, `decimation` physics steps per control step, zero actions = PD toward the default pose,
every env put back to the default standing state each 50 control steps). Prints one JSON line:
physics steps per wall second and per CPU second of this process."""

import argparse
import json
import os
import sys
import time

import mujoco

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from g1 import G1, joint_table  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assets", default=os.environ.get("PHYSHSI_ASSETS", "../shared"))
    ap.add_argument("--envs", type=int, default=1)
    ap.add_argument("--steps", type=int, default=50, help="timed control steps per env")
    ap.add_argument("--decimation", type=int, default=4)
    ap.add_argument("--no-self-collision", action="store_true")
    ap.add_argument("--physhsi", default="target/release/physhsi", help="the physhsi binary (for its joint table)")
    args = ap.parse_args()
    if args.envs < 1 or args.steps < 1 or args.decimation < 1:
        sys.exit("--envs, --steps and --decimation must be at least 1")
    g1 = G1(args.assets, joint_table(args.physhsi), self_collision=not args.no_self_collision)
    worlds = [mujoco.MjData(g1.model) for _ in range(args.envs)]
    for d in worlds:
        g1.reset_standing(d)

    def control_step(k):
        for d in worlds:
            if k % 50 == 49:
                g1.reset_standing(d)
            for _ in range(args.decimation):
                g1.pd(d, g1.q_default)
                mujoco.mj_step(g1.model, d)

    for k in range(5):
        control_step(k)
    wall, cpu = time.perf_counter(), time.process_time()
    for k in range(args.steps):
        control_step(k)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    physics = args.envs * args.steps * args.decimation
    print(json.dumps({
        "mujoco": mujoco.__version__,
        "envs": args.envs,
        "self_collision": not args.no_self_collision,
        "physics_steps_per_s": physics / wall,
        "physics_steps_per_cpu_s": physics / cpu if cpu > 0 else None,
    }))


if __name__ == "__main__":
    main()
