"""The G1 in MuJoCo as physhsi builds it: the shared URDF (its STL meshes become MuJoCo's convex
hulls) on a free joint, a floor plane, physhsi's own joint table (`physhsi data joints`: PD gains,
effort limits, default pose, in joint order), explicit PD torques clipped to the efforts,
armature 0.01, 5 ms physics steps. Shared by the MuJoCo cross-checks and benchmarks in this
folder."""

import json
import os
import subprocess
import sys

import mujoco
import numpy as np

DT = 0.005
ARMATURE = 0.01
DEFAULT_ROOT_HEIGHT = 0.8


def joint_table(physhsi):
    """The joint table printed by `physhsi data joints` (a list of dicts in joint order)."""
    out = subprocess.run([physhsi, "data", "joints"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


class G1:
    """A compiled model with the PD law of its 29 joints."""

    def __init__(self, assets, joints, self_collision=True, boxes=()):
        """`joints`: [`joint_table`]; `boxes`: static boxes `(name, half_extents, centre,
        quat_wxyz)` added to the world."""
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
        if names != [j["name"] for j in joints]:
            sys.exit(f"the URDF's joint order in MuJoCo {names} is not physhsi's {[j['name'] for j in joints]}")
        self.kp = np.array([j["kp"] for j in joints])
        self.kd = np.array([j["kd"] for j in joints])
        self.effort = np.array([j["effort"] for j in joints])
        self.q_default = np.array([j["standing_default"] for j in joints])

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
