"""The G1 in MuJoCo as physhsi builds it: the shared URDF (its STL meshes become MuJoCo's convex
hulls) on a free joint, a floor plane, the spec's PD gains and default pose, torques clipped to
the URDF efforts, armature 0.01, 5 ms physics steps. Shared by the MuJoCo cross-checks and
benchmarks in this folder (facts from the spec; no code from elsewhere)."""

import os
import sys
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
ARMATURE = 0.01
DEFAULT_ROOT_HEIGHT = 0.8


def gains(name):
    """(kp, kd) of joint `name`."""
    found = [(kp, kd) for key, kp, kd in GAIN_TABLE if key in name]
    if not found:
        sys.exit(f"joint {name!r} matches no gain group")
    return found[-1]


def standing_default(name):
    """The spec's standing default angle of joint `name` (rad)."""
    side = 1.0 if name.startswith("left") else -1.0
    base = name.removeprefix("left_").removeprefix("right_")
    return {
        "hip_pitch_joint": -0.1,
        "knee_joint": 0.3,
        "ankle_pitch_joint": -0.2,
        "shoulder_roll_joint": 0.1 * side,
        "elbow_joint": 1.2,
    }.get(base, 0.0)


def efforts(urdf_path):
    """Joint name -> URDF effort limit (N·m)."""
    out = {}
    for joint in ET.parse(urdf_path).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            out[joint.get("name")] = float(limit.get("effort"))
    return out


class G1:
    """A compiled model with the PD law of its 29 joints."""

    def __init__(self, assets, self_collision=True, boxes=()):
        """`boxes`: static boxes `(name, half_extents, centre, quat_wxyz)` added to the world."""
        urdf = os.path.join(assets, "assets/g1/urdf/g1_29dof.urdf")
        spec = mujoco.MjSpec.from_file(urdf)
        spec.meshdir = os.path.join(assets, "assets/g1/meshes")
        spec.option.timestep = DT
        spec.worldbody.first_body().add_freejoint()
        if not self_collision:
            # Robot geoms collide with the scene (contype 2 / conaffinity 1 there), not each other.
            for geom in spec.geoms:
                geom.contype, geom.conaffinity = 1, 2
        scene = [spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])]
        for name, half, centre, quat in boxes:
            body = spec.worldbody.add_body(pos=list(centre), quat=list(quat))
            scene.append(body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half)))
        for geom in scene:
            geom.contype, geom.conaffinity = 2, 1
        self.model = spec.compile()
        self.model.dof_armature[6:] = ARMATURE
        self.scene_geoms = {self.model.geom(g.name).id for g in scene}
        names = [self.model.joint(i).name for i in range(1, self.model.njnt)]
        limits = efforts(urdf)
        self.kp = np.array([gains(n)[0] for n in names])
        self.kd = np.array([gains(n)[1] for n in names])
        self.effort = np.array([limits[n] for n in names])
        self.q_default = np.array([standing_default(n) for n in names])

    def pd(self, data, target):
        """Writes the clipped PD torques toward `target` into `data`."""
        tau = self.kp * (target - data.qpos[7:]) - self.kd * data.qvel[6:]
        data.qfrc_applied[6:] = np.clip(tau, -self.effort, self.effort)

    def reset_standing(self, data):
        """The default standing state at rest, pelvis at the default height, facing +x."""
        mujoco.mj_resetData(self.model, data)
        data.qpos[2] = DEFAULT_ROOT_HEIGHT
        data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        data.qpos[7:] = self.q_default
