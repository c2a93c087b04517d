#!/usr/bin/env python3
"""MuJoCo cross-check of the release's 136 stable sitting poses (issue 14, item 6).

The same test as `tests/tests/stable_sitting.rs` (our rapier G1), run in MuJoCo with the G1
from the shared URDF (its STL meshes as MuJoCo's convex hulls, every non-adjacent body pair
colliding, as the release does): each pose is placed on the release's stand-up chair (a
0.4 x 0.8 x 0.01 m static platform centred on the stored chair state), lifted straight up out of
any initial penetration (at most 0.1 m), its velocities zeroed, and held for 2 s with the
explicit PD law with physhsi's own gains and effort limits (`physhsi data joints`; 5 ms physics
steps, armature 0.01). Seated = the pelvis moves less than 5 cm from where it was
placed. Answers whether ~90 % of these poses are physically holdable with a pure PD hold.

Needs `pip install mujoco numpy` and the release build of `physhsi` (it exports the `.pt`
poses to `.npz` with `physhsi data export`):

    python3 tools/mujoco/stable_sitting.py --physhsi target/release/physhsi --json out.json
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from g1 import DT, G1, joint_table  # noqa: E402

HOLD_S = 2.0
SEATED_DRIFT_M = 0.05
MAX_LIFT_M = 0.1
CHAIR_HALF = (0.2, 0.4, 0.005)


def penetration(g1, data):
    """Deepest penetration of the robot into the top of the floor or the chair (m, >= 0): only
    contacts with a mostly vertical normal count; contacts of the robot with itself and with the
    platform's underside or edges are left out (lifting cannot resolve them)."""
    mujoco.mj_forward(g1.model, data)
    scene = g1.scene_geoms
    deepest = 0.0
    for c in data.contact[: data.ncon]:
        if (c.geom1 in scene) != (c.geom2 in scene) and abs(c.frame[2]) > 0.7:
            deepest = max(deepest, -c.dist)
    return deepest


def hold(assets, joints, pose, self_collision):
    root, chair = pose["root_states"], pose["chair_states"]
    xyzw = chair[3:7]
    box = ("chair", CHAIR_HALF, chair[:3], [xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
    g1 = G1(assets, joints, self_collision, boxes=[box])
    model = g1.model
    data = mujoco.MjData(model)
    r = root
    data.qpos[:3] = r[:3]
    data.qpos[3:7] = [r[6], r[3], r[4], r[5]]
    data.qpos[7:] = pose["dof_pos"]
    lift = 0.0
    for _ in range(20):
        depth = penetration(g1, data)
        if depth < 1e-4 or lift >= MAX_LIFT_M:
            break
        step = min(depth + 1e-3, MAX_LIFT_M - lift)
        data.qpos[2] += step
        lift += step
    mujoco.mj_forward(model, data)
    placed = data.qpos[:3].copy()
    target = np.array(pose["dof_pos"], dtype=np.float64)
    drift = 0.0
    for _ in range(int(round(HOLD_S / DT))):
        g1.pd(data, target)
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)):
            return lift, float("inf")
        drift = max(drift, float(np.linalg.norm(data.qpos[:3] - placed)))
    return lift, drift


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assets", default=os.environ.get("PHYSHSI_ASSETS", "../shared"))
    ap.add_argument("--physhsi", default="target/release/physhsi", help="the physhsi binary")
    ap.add_argument("--json", help="write the per-pose results here")
    ap.add_argument("--no-self-collision", action="store_true", help="robot bodies do not collide with each other")
    args = ap.parse_args()
    folder = os.path.join(args.assets, "data/physhsi/dataset/stable_sit_pos")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".pt"))
    if not files:
        sys.exit(f"no .pt poses in {folder}")
    joints = joint_table(args.physhsi)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            npz = os.path.join(tmp, name + ".npz")
            subprocess.run(
                [args.physhsi, "data", "export", os.path.join(folder, name), "--npz", npz],
                check=True,
                capture_output=True,
            )
            pose = dict(np.load(npz))
            lift, drift = hold(args.assets, joints, pose, not args.no_self_collision)
            results.append({"pose": name, "lift_m": lift, "drift_m": drift, "seated": drift < SEATED_DRIFT_M})
    seated = sum(r["seated"] for r in results)
    drifts = sorted(r["drift_m"] for r in results)
    lifts = sorted(r["lift_m"] for r in results)
    failed_box = sum(1 for r in results if not r["seated"] and "_box" in r["pose"])
    collisions = "without" if args.no_self_collision else "with"
    print(f"MuJoCo {mujoco.__version__}, {collisions} self-collision: {seated}/{len(results)} = {100 * seated / len(results):.1f} % seated "
          f"(pelvis drift < {SEATED_DRIFT_M} m over {HOLD_S} s); median drift {100 * drifts[len(drifts) // 2]:.1f} cm; "
          f"lift median {100 * lifts[len(lifts) // 2]:.1f} cm, max {100 * lifts[-1]:.1f} cm; "
          f"failures: {failed_box} _box, {len(results) - seated - failed_box} _plane")
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            json.dump(results, f, indent=1)
        os.replace(args.json + ".tmp", args.json)


if __name__ == "__main__":
    main()
