#!/usr/bin/env python3
"""MuJoCo reference for `physhsi data contact-fidelity --mujoco`: the same starts and PD targets
in MuJoCo, with the same statistics by the same definitions.

Reads the scenario file physhsi writes (`--scenario`: physics step, substeps per 50 Hz control
step, friction, the stance and fall thresholds, and per start the root pose and velocities, the
joint angles and velocities and one row of joint targets per control step), runs each start on
the G1 of `g1.py` (the shared URDF, physhsi's joint table, explicit PD clipped to the efforts at
the scenario's step; every geom's sliding friction set to the scenario's, MuJoCo taking the
larger of two; physhsi's pelvis harness, `PelvisHarness`, toward each control step's root target
as a force and torque at the pelvis's centre of mass every substep), and prints one JSON line: {"mujoco": version, "stats": {...}} with the fields
of physhsi's `FootStats`.

A foot is in stance over a control step when the clip plants it over that step (the scenario's
`planted` flags, from the clip's kinematics) and the normal force of its contacts with the floor
exceeds the threshold at both ends; slip is the horizontal speed of the `*_ankle_roll_link`
origin over the step, yaw rate the wrapped change of that link's heading; a start stops
counting once the pelvis is below the height limit or tilted past the tilt limit."""

import argparse
import json
import math
import os
import sys
import time

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from g1 import G1, joint_table  # noqa: E402

FEET = ("left_ankle_roll_link", "right_ankle_roll_link")


def heading(xmat):
    """Heading of a body's x axis from its row-major rotation matrix."""
    return math.atan2(xmat[3], xmat[0])


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def foot_forces(model, data, feet, floor):
    """Normal force of each foot's contacts with the floor (N)."""
    forces = [0.0, 0.0]
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = c.geom1, c.geom2
        if floor not in (g1, g2):
            continue
        body = model.geom_bodyid[g2 if g1 == floor else g1]
        if body in feet:
            mujoco.mj_contactForce(model, data, i, f6)
            forces[feet.index(body)] += abs(f6[0])
    return forces


def upright(data, scenario):
    w, x, y, z = data.qpos[3:7]
    up_z = 1.0 - 2.0 * (x * x + y * y)
    tilt = math.acos(max(-1.0, min(1.0, up_z)))
    return data.qpos[2] > scenario["upright_min_height"] and tilt < scenario["upright_max_tilt"]


def pelvis_rotation(data):
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, data.qpos[3:7])
    return rot.reshape(3, 3)


def harness_wrench(data, target, gains):
    """physhsi's `PelvisHarness::wrench` (world frame): k·(p* − p) + d·(v* − v) and
    k_r·e + d_r·(ω* − ω), e the rotation vector of rot*·rot⁻¹."""
    k, d, kr, dr = gains
    rot = pelvis_rotation(data)
    target = np.asarray(target, dtype=float)
    force = k * (target[0:3] - data.qpos[0:3]) + d * (target[7:10] - data.qvel[0:3])
    turn_quat = np.zeros(4)
    inverse = np.zeros(4)
    mujoco.mju_negQuat(inverse, data.qpos[3:7])
    mujoco.mju_mulQuat(turn_quat, target[3:7], inverse)
    turn = np.zeros(3)
    mujoco.mju_quat2Vel(turn, turn_quat, 1.0)
    # The free joint's angular velocity is in the body frame; the harness works in the world's.
    omega = rot @ data.qvel[3:6]
    torque = kr * turn + dr * (target[10:13] - omega)
    return force, torque


def start_state(robot, data, s):
    mujoco.mj_resetData(robot.model, data)
    data.qpos[0:3] = s["root_pos"]
    data.qpos[3:7] = s["root_quat_wxyz"]
    lo, hi = robot.model.jnt_range[1:, 0], robot.model.jnt_range[1:, 1]
    data.qpos[7:] = np.clip(s["q"], lo, hi)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(s["root_quat_wxyz"], dtype=float))
    data.qvel[0:3] = s["root_lin_vel_world"]
    # MuJoCo's free joint takes the angular velocity in the body frame.
    data.qvel[3:6] = rot.reshape(3, 3).T @ np.asarray(s["root_ang_vel_world"])
    data.qvel[6:] = s["qd"]
    mujoco.mj_forward(robot.model, data)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assets", default=os.environ.get("PHYSHSI_ASSETS", "../shared"))
    ap.add_argument("--physhsi", default="target/release/physhsi", help="the physhsi binary (for its joint table)")
    ap.add_argument("--scenario", required=True, help="the scenario file physhsi wrote")
    args = ap.parse_args()
    with open(args.scenario) as f:
        scenario = json.load(f)
    robot = G1(args.assets, joint_table(args.physhsi))
    model = robot.model
    model.opt.timestep = scenario["physics_dt"]
    model.geom_friction[:, 0] = scenario["friction"]
    floor = model.geom("floor").id
    feet = [model.body(name).id for name in FEET]
    pelvis = model.body("pelvis").id
    gains = scenario["harness"]
    harnessed = any(g != 0.0 for g in gains)
    substeps, threshold = scenario["substeps"], scenario["stance_force_n"]
    control_dt = scenario["physics_dt"] * substeps
    data = mujoco.MjData(model)
    slips, yaws = [], []
    fell, upright_steps_total, physics_steps = 0, 0, 0
    clock = time.perf_counter()
    for s in scenario["starts"]:
        start_state(robot, data, s)

        def sample():
            forces = foot_forces(model, data, feet, floor)
            return [(data.xpos[b, :2].copy(), heading(data.xmat[b]), forces[k]) for k, b in enumerate(feet)]

        previous = sample()
        upright_steps = 0
        for target, root, planted in zip(s["targets"], s["root_targets"], s["planted"]):
            target = np.asarray(target)
            for _ in range(substeps):
                robot.pd(data, target)
                if harnessed:
                    data.xfrc_applied[pelvis, 0:3], data.xfrc_applied[pelvis, 3:6] = harness_wrench(data, root, gains)
                mujoco.mj_step(model, data)
            physics_steps += substeps
            # mj_step leaves the body poses of the step's start: bring them to its end.
            mujoco.mj_kinematics(model, data)
            if not np.all(np.isfinite(data.qpos)) or not upright(data, scenario):
                break
            upright_steps += 1
            now = sample()
            for (p0, y0, f0), (p1, y1, f1), plant in zip(previous, now, planted):
                if plant and f0 > threshold and f1 > threshold:
                    slips.append(float(np.linalg.norm(p1 - p0)) / control_dt)
                    yaws.append(math.degrees(abs(wrap(y1 - y0))) / control_dt)
            previous = now
        fell += upright_steps < len(s["targets"])
        upright_steps_total += upright_steps
    seconds = time.perf_counter() - clock

    def summary(v):
        if not v:
            return [0.0, 0.0, 0.0]
        v = sorted(v)
        rank = lambda p: v[int(round((len(v) - 1) * p))]  # noqa: E731
        return [sum(v) / len(v), rank(0.5), rank(0.9)]

    n = len(scenario["starts"])
    print(json.dumps({
        "mujoco": mujoco.__version__,
        "stats": {
            "rollouts": n,
            "fell": fell,
            "upright_s_mean": upright_steps_total * control_dt / max(n, 1),
            "stance_samples": len(slips),
            "slip_m_s": summary(slips),
            "yaw_rate_deg_s": summary(yaws),
            "physics_steps_per_s": physics_steps / max(seconds, 1e-9),
        },
    }))


if __name__ == "__main__":
    main()
