#!/usr/bin/env python3
"""MuJoCo cross-check of the release's 136 stable sitting poses (issue 14, item 6).

The same test as `tests/tests/stable_sitting.rs` (our rapier G1), run in MuJoCo with the G1
from the shared URDF (its STL meshes as MuJoCo's convex hulls, every non-adjacent body pair
colliding, as the release does): each pose is placed on the release's stand-up chair (a
0.4 x 0.8 x 0.01 m static platform centred on the stored chair state), lifted straight up out of
any initial penetration (at most 0.1 m), its velocities zeroed, and held for 2 s with the
explicit PD law of the spec (kp/kd per joint group, torques clipped to the URDF effort, 5 ms
physics steps, armature 0.01). Seated = the pelvis moves less than 5 cm from where it was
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
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

# Spec §1.2 PD gains by joint-name group (the last matching key wins, as in physhsi-sim).
GAIN_TABLE = [
    ("hip_yaw", 150.0, 2.0),
    ("hip_roll", 150.0, 2.0),
    ("hip_pitch", 150.0, 2.0),
    ("knee", 300.0, 4.0),
    ("ankle", 40.0, 1.0),
    ("waist_yaw", 300.0, 4.0),
    ("waist_roll", 300.0, 4.0),
    ("waist_pitch", 300.0, 4.0),
    ("shoulder", 200.0, 3.0),
    ("elbow", 100.0, 1.0),
    ("wrist", 20.0, 0.5),
]
DT = 0.005
HOLD_S = 2.0
SEATED_DRIFT_M = 0.05
MAX_LIFT_M = 0.1
CHAIR_HALF = (0.2, 0.4, 0.005)
ARMATURE = 0.01


def gains(name):
    found = [(kp, kd) for key, kp, kd in GAIN_TABLE if key in name]
    if not found:
        sys.exit(f"joint {name!r} matches no gain group")
    return found[-1]


def efforts(urdf_path):
    """Joint name -> URDF effort limit."""
    out = {}
    for joint in ET.parse(urdf_path).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            out[joint.get("name")] = float(limit.get("effort"))
    return out


def build_model(assets, chair_pos, chair_quat_wxyz, self_collision=True):
    urdf = os.path.join(assets, "assets/g1/urdf/g1_29dof.urdf")
    spec = mujoco.MjSpec.from_file(urdf)
    spec.meshdir = os.path.join(assets, "assets/g1/meshes")
    spec.option.timestep = DT
    spec.worldbody.first_body().add_freejoint()
    if not self_collision:
        # Robot geoms collide with the scene (contype 2 / conaffinity 1 there) but not each other.
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = 1, 2
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])
    chair = spec.worldbody.add_body(pos=chair_pos, quat=chair_quat_wxyz)
    chair.add_geom(name="chair", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(CHAIR_HALF))
    for name in ("floor", "chair"):
        spec.geom(name).contype, spec.geom(name).conaffinity = 2, 1
    model = spec.compile()
    model.dof_armature[6:] = ARMATURE
    return model, urdf


def penetration(model, data):
    """Deepest penetration of the robot into the top of the floor or the chair (m, >= 0): only
    contacts with a mostly vertical normal count; contacts of the robot with itself and with the
    platform's underside or edges are left out (lifting cannot resolve them)."""
    mujoco.mj_forward(model, data)
    scene = {model.geom("floor").id, model.geom("chair").id}
    deepest = 0.0
    for c in data.contact[: data.ncon]:
        if (c.geom1 in scene) != (c.geom2 in scene) and abs(c.frame[2]) > 0.7:
            deepest = max(deepest, -c.dist)
    return deepest


def hold(assets, pose, self_collision):
    root, chair = pose["root_states"], pose["chair_states"]
    xyzw = chair[3:7]
    model, urdf = build_model(assets, chair[:3], [xyzw[3], xyzw[0], xyzw[1], xyzw[2]], self_collision)
    limits = efforts(urdf)
    names = [model.joint(i).name for i in range(1, model.njnt)]
    kp = np.array([gains(n)[0] for n in names])
    kd = np.array([gains(n)[1] for n in names])
    effort = np.array([limits[n] for n in names])
    data = mujoco.MjData(model)
    r = root
    data.qpos[:3] = r[:3]
    data.qpos[3:7] = [r[6], r[3], r[4], r[5]]
    data.qpos[7:] = pose["dof_pos"]
    lift = 0.0
    for _ in range(20):
        depth = penetration(model, data)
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
        q, qd = data.qpos[7:], data.qvel[6:]
        data.qfrc_applied[6:] = np.clip(kp * (target - q) - kd * qd, -effort, effort)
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
            lift, drift = hold(args.assets, pose, not args.no_self_collision)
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
