//! The canonical motion clip: one robot trajectory (and optionally one object track) at a fixed
//! frame rate, with its joint order, labels, key frames and provenance. All arrays are flat,
//! row-major f32 in SI units; quaternions are (x, y, z, w). See `docs/motion_format.md`.

use physhsi_math::{Quat, Vec3, quat_from_xyzw};

/// Kind of the object a clip interacts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// A carried box (centre of the box).
    Box,
    /// A chair seat (the sitting reference point on the seat).
    Chair,
    /// A bed or sofa (the lying reference point on its top face).
    Bed,
    /// The release's far "target" of loco clips: a constant world offset 10–13 m ahead.
    FarTarget,
}

/// The object's trajectory, one pose per clip frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectTrack {
    /// What the object is.
    pub kind: ObjectKind,
    /// World positions, `frames × 3`.
    pub pos: Vec<f32>,
    /// World orientations (x, y, z, w), `frames × 4`.
    pub quat: Vec<f32>,
    /// Bounding-box size (x, y, z) in metres, when the data defines it.
    pub size: Option<[f32; 3]>,
    /// Name of the synthesis rule that produced the track (see [`crate::objects::ObjectRule`]).
    pub rule: String,
}

/// A named key frame (e.g. `pick_up` = φ1, `place` = φ2 of the paper).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyFrame {
    /// Name of the event.
    pub name: String,
    /// Frame index.
    pub frame: usize,
}

/// Where a clip came from and what was done to it.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// The source file (as given to the importer).
    pub source: String,
    /// Size of the source file in bytes.
    pub source_bytes: u64,
    /// Every key of the source file, in file order.
    pub source_keys: Vec<String>,
    /// Tool and version that wrote the clip.
    pub writer: String,
    /// Every change applied on top of the source values, in order (named rules with values).
    pub adjustments: Vec<String>,
}

/// One motion clip in the canonical layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Clip name (the source file stem by default).
    pub name: String,
    /// Frame rate in Hz.
    pub fps: f32,
    /// Joint names, in the order of the joint arrays.
    pub joint_names: Vec<String>,
    /// Body names of `body_pos`.
    pub body_names: Vec<String>,
    /// Pelvis world position, `frames × 3`.
    pub root_pos: Vec<f32>,
    /// Pelvis world orientation (x, y, z, w), `frames × 4`.
    pub root_quat: Vec<f32>,
    /// Base height: pelvis z minus the lower ankle-pitch frame z, `frames`.
    pub base_height: Vec<f32>,
    /// Joint positions (rad), `frames × joints`.
    pub joint_pos: Vec<f32>,
    /// Joint velocities (rad/s), `frames × joints`.
    pub joint_vel: Vec<f32>,
    /// Body positions relative to the pelvis, in world axes, `frames × bodies × 3`.
    pub body_pos: Vec<f32>,
    /// The object track, if the clip has one.
    pub object: Option<ObjectTrack>,
    /// Skill label (`loco`, `pickUp`, …).
    pub skill: Option<String>,
    /// Stage label within a skill (`pickUp`, `carryWith`, `putDown`).
    pub stage: Option<String>,
    /// Key frames, in frame order.
    pub key_frames: Vec<KeyFrame>,
    /// Provenance.
    pub provenance: Provenance,
    /// Source values the canonical layout has no field for, kept verbatim.
    pub extras: Vec<(String, crate::pt::PyValue)>,
}

/// Why a clip is internally inconsistent.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("clip {clip}: {reason}")]
pub struct ClipError {
    /// The clip name.
    pub clip: String,
    /// What is wrong.
    pub reason: String,
}

impl Clip {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.base_height.len()
    }

    /// Number of joints.
    pub fn num_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// Duration in seconds from the first to the last frame.
    pub fn duration(&self) -> f32 {
        self.frames().saturating_sub(1) as f32 / self.fps
    }

    /// Pelvis position at frame `i`.
    pub fn root_pos_at(&self, i: usize) -> Vec3 {
        Vec3::new(self.root_pos[3 * i], self.root_pos[3 * i + 1], self.root_pos[3 * i + 2])
    }

    /// Pelvis orientation at frame `i` (normalised).
    pub fn root_rot_at(&self, i: usize) -> Quat {
        let q = &self.root_quat[4 * i..4 * i + 4];
        quat_from_xyzw([q[0], q[1], q[2], q[3]])
    }

    /// Joint positions at frame `i`.
    pub fn joint_pos_at(&self, i: usize) -> &[f32] {
        let j = self.num_joints();
        &self.joint_pos[j * i..j * (i + 1)]
    }

    /// Joint velocities at frame `i`.
    pub fn joint_vel_at(&self, i: usize) -> &[f32] {
        let j = self.num_joints();
        &self.joint_vel[j * i..j * (i + 1)]
    }

    /// Offset of body `b` from the pelvis (world axes) at frame `i`.
    pub fn body_offset_at(&self, i: usize, b: usize) -> Vec3 {
        let k = 3 * (i * self.body_names.len() + b);
        Vec3::new(self.body_pos[k], self.body_pos[k + 1], self.body_pos[k + 2])
    }

    /// Index of the body called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.body_names.iter().position(|b| b == name)
    }

    /// Object position and orientation at frame `i`, if the clip has an object.
    pub fn object_pose_at(&self, i: usize) -> Option<(Vec3, Quat)> {
        self.object.as_ref().map(|o| {
            let p = Vec3::new(o.pos[3 * i], o.pos[3 * i + 1], o.pos[3 * i + 2]);
            let q = &o.quat[4 * i..4 * i + 4];
            (p, quat_from_xyzw([q[0], q[1], q[2], q[3]]))
        })
    }

    /// The key frame called `name`.
    pub fn key_frame(&self, name: &str) -> Option<usize> {
        self.key_frames.iter().find(|k| k.name == name).map(|k| k.frame)
    }

    /// Recomputes the joint velocities from the joint positions as forward differences × fps,
    /// the release's definition (the last frame repeats the one before it).
    pub fn recompute_joint_velocities(&mut self) {
        let (t, j, fps) = (self.frames(), self.num_joints(), self.fps);
        for i in 0..t {
            let a = i.min(t.saturating_sub(2));
            let b = (a + 1).min(t - 1);
            for k in 0..j {
                self.joint_vel[i * j + k] = (self.joint_pos[b * j + k] - self.joint_pos[a * j + k]) * fps;
            }
        }
    }

    /// Checks that every array has the length its shape implies, the frame rate is positive and
    /// finite, there is at least one frame, every value is finite and key frames are in range.
    pub fn validate(&self) -> Result<(), ClipError> {
        let fail = |reason: String| Err(ClipError { clip: self.name.clone(), reason });
        let t = self.frames();
        if t == 0 {
            return fail("has no frames".into());
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return fail(format!("fps {} is not a positive number", self.fps));
        }
        let j = self.num_joints();
        let b = self.body_names.len();
        let mut arrays: Vec<(&str, &[f32], usize)> = vec![
            ("root_pos", &self.root_pos, 3 * t),
            ("root_quat", &self.root_quat, 4 * t),
            ("base_height", &self.base_height, t),
            ("joint_pos", &self.joint_pos, j * t),
            ("joint_vel", &self.joint_vel, j * t),
            ("body_pos", &self.body_pos, 3 * b * t),
        ];
        if let Some(o) = &self.object {
            arrays.push(("object_pos", &o.pos, 3 * t));
            arrays.push(("object_quat", &o.quat, 4 * t));
        }
        for (name, a, n) in arrays {
            if a.len() != n {
                return fail(format!("{name} has {} values, {t} frames need {n}", a.len()));
            }
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return fail(format!("{name}[{i}] is {} (not finite)", a[i]));
            }
        }
        for q in self.root_quat.chunks_exact(4) {
            let n2: f32 = q.iter().map(|x| x * x).sum();
            if n2 < 1e-6 {
                return fail(format!("root_quat {q:?} has zero norm"));
            }
        }
        if let Some(k) = self.key_frames.iter().find(|k| k.frame >= t) {
            return fail(format!("key frame {} at {} is past the last frame {}", k.name, k.frame, t - 1));
        }
        Ok(())
    }
}
