"""Zero actions from the default standing pose in MuJoCo: does the G1 stand on its PD law alone?

The same G1 as physhsi builds it (`g1.py`: the shared URDF, physhsi's joint table, explicit PD
every 5 ms clipped to the efforts), released at rest in the default standing pose with the PD
targets held there, with and without self-collision. Prints the pelvis height, forward drift and
pitch every 0.5 s, and one JSON line with the time the pelvis first drops below 0.5 m. physhsi's
own figure for the same test is `cargo test --release -p physhsi-sim --test sanity passive --
--ignored --nocapture` (upright 0.90 s, pitch +0.52 rad, then falls forward).

    python3 tools/mujoco/passive_standing.py --physhsi target/release/physhsi
"""

import argparse
import json
import os
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from g1 import DT, G1, joint_table  # noqa: E402

FALLEN_HEIGHT = 0.5


def pitch_of(quat_wxyz):
    w, x, y, z = quat_wxyz
    return float(np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0)))


def run(robot, seconds):
    data = mujoco.MjData(robot.model)
    robot.reset_standing(data)
    rows, fallen_at = [], None
    for k in range(int(round(seconds / DT))):
        robot.pd(data, robot.q_default)
        mujoco.mj_step(robot.model, data)
        t = (k + 1) * DT
        if fallen_at is None and data.qpos[2] < FALLEN_HEIGHT:
            fallen_at = t
        if (k + 1) % int(round(0.5 / DT)) == 0:
            rows.append((t, float(data.qpos[2]), float(data.qpos[0]), pitch_of(data.qpos[3:7])))
    return rows, fallen_at


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--physhsi", required=True, help="the physhsi binary (for `physhsi data joints`)")
    ap.add_argument("--assets", default=os.environ.get("PHYSHSI_ASSETS", "../shared"))
    ap.add_argument("--seconds", type=float, default=3.0)
    args = ap.parse_args()
    joints = joint_table(args.physhsi)
    report = {}
    for self_collision in (True, False):
        robot = G1(args.assets, joints, self_collision=self_collision)
        rows, fallen_at = run(robot, args.seconds)
        label = "self-collision" if self_collision else "no self-collision"
        print(f"MuJoCo {mujoco.__version__}, {label}:")
        for t, z, x, pitch in rows:
            print(f"  t={t:.1f} s  pelvis z={z:.3f} m  forward x={x:+.3f} m  pitch={pitch:+.2f} rad")
        report[label] = {"fallen_at_s": fallen_at}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
