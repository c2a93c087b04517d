//! The motion library: clips grouped into skills with per-clip weights, (clip, time) sampling
//! that can honour `rsi_skipped_range`, interpolated robot and object state at any time, and the
//! derived quantities the features need.

use std::path::Path;

use physhsi_math::{Quat, Vec3};
use rand::Rng;

use crate::clip::{Clip, ObjectKind};
use crate::derived::{AngVelMethod, angular_velocity, linear_velocity};
use crate::features::{AmpLayout, KinematicFrame, ObjectPose};
use crate::format::{Expect, read_clip};
use crate::import::{DATA_FPS, ImportOptions, clip_from_pt};
use crate::interp::QuatInterp;
use crate::joints::{NUM_END_EFFECTORS, g1_joint_names};
use crate::objects::{ObjectRule, StandUpRule};
use crate::sample::{bracket, sample_frame};
use crate::skills::SkillConfig;

/// How heights are re-grounded when a state is used to place the robot (RSI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "grounding")]
pub enum Grounding {
    /// Heights as stored (after the import rule's adjustments).
    Raw,
    /// z ← z − (z_pelvis − base_height) + `clearance` for the robot and its object: the lower
    /// ankle-pitch frame ends up `clearance` above the floor (release: 0.05 m ≈ the ankle-pitch
    /// frame's height above the sole, 0.0176 + 0.035 m).
    AnkleClearance {
        /// Height of the lower ankle-pitch frame above the floor.
        clearance: f32,
    },
}

/// The release's ankle clearance of the re-grounding rule.
pub const RELEASE_ANKLE_CLEARANCE: f32 = 0.05;

impl Grounding {
    /// The release's rule for a skill: lieDown clips keep raw heights (their −0.11 m root bias
    /// is applied at import), every other skill is re-grounded with 0.05 m clearance.
    pub fn release_for_skill(skill: &str) -> Self {
        if skill == "lieDown" {
            Grounding::Raw
        } else {
            Grounding::AnkleClearance { clearance: RELEASE_ANKLE_CLEARANCE }
        }
    }
}

/// Options of the library.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LibraryOptions {
    /// Angular velocity derivation (paper: quaternion differences; official: Euler rates).
    pub ang_vel: AngVelMethod,
    /// Quaternion interpolation (paper: slerp; official: nlerp).
    pub quat_interp: QuatInterp,
    /// Required data frame rate (Hz).
    pub fps: f32,
    /// Reject RSI times inside `rsi_skipped_range` (the release's liedown and standup libraries
    /// do; carrybox, sitdown and styleloco ignore the range). Default: honour it everywhere.
    pub honour_rsi_skipped_range: bool,
    /// Import stand-up `.pt` clips with `base_height` replaced by the absolute pelvis z, as the
    /// release's standup library does ([`crate::objects::StandUpRule::absolute_base_height`]).
    pub stand_up_absolute_base_height: bool,
}

impl Default for LibraryOptions {
    fn default() -> Self {
        Self {
            ang_vel: AngVelMethod::QuatDiff,
            quat_interp: QuatInterp::Slerp,
            fps: DATA_FPS,
            honour_rsi_skipped_range: true,
            stand_up_absolute_base_height: false,
        }
    }
}

impl LibraryOptions {
    /// The released code's choices for a task (`profile = "official"`).
    pub fn official(task: &str) -> Self {
        Self {
            ang_vel: AngVelMethod::EulerRate,
            quat_interp: QuatInterp::Nlerp,
            fps: DATA_FPS,
            honour_rsi_skipped_range: matches!(task, "liedown" | "standup"),
            stand_up_absolute_base_height: true,
        }
    }
}

/// A clip in the library with its derived tracks.
#[derive(Debug, Clone)]
pub struct LibClip {
    /// The clip.
    pub clip: Clip,
    /// Index of its skill.
    pub skill: usize,
    /// Sampling weight.
    pub weight: f32,
    /// RSI skipped range in data frames.
    pub rsi_skipped_range: Option<(f32, f32)>,
    /// Re-grounding rule.
    pub grounding: Grounding,
    /// World linear velocity per frame.
    pub lin_vel: Vec<Vec3>,
    /// World angular velocity per frame.
    pub ang_vel: Vec<Vec3>,
}

/// A skill: name and member clips.
#[derive(Debug, Clone, PartialEq)]
pub struct Skill {
    /// Skill name.
    pub name: String,
    /// Indices of its clips in the library.
    pub clips: Vec<usize>,
}

/// The interpolated state of a clip at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionState {
    /// Clip index.
    pub clip: usize,
    /// Time in seconds from the clip start.
    pub time: f32,
    /// Pelvis world position.
    pub root_pos: Vec3,
    /// Pelvis world orientation.
    pub root_rot: Quat,
    /// Pelvis world linear velocity (reference).
    pub lin_vel: Vec3,
    /// Pelvis world angular velocity (reference).
    pub ang_vel: Vec3,
    /// Base height above the lower ankle-pitch frame.
    pub base_height: f32,
    /// Joint positions.
    pub joint_pos: Vec<f32>,
    /// Joint velocities.
    pub joint_vel: Vec<f32>,
    /// World end-effector positions (left palm, right palm, left ankle, right ankle, head).
    pub end_effectors: [Vec3; NUM_END_EFFECTORS],
    /// The object, if the clip has one.
    pub object: Option<ObjectPose>,
    /// Kind of the object.
    pub object_kind: Option<ObjectKind>,
}

impl MotionState {
    /// The state as a [`KinematicFrame`] for the discriminator features.
    pub fn kinematic_frame(&self) -> KinematicFrame<'_> {
        KinematicFrame {
            root_pos: self.root_pos,
            root_rot: self.root_rot,
            lin_vel: self.lin_vel,
            ang_vel: self.ang_vel,
            base_height: self.base_height,
            joint_pos: &self.joint_pos,
            end_effectors: self.end_effectors,
            object: self.object,
            marker: None,
        }
    }

    /// The features of this state in `layout`.
    pub fn features(&self, layout: &AmpLayout) -> Vec<f32> {
        let mut out = vec![0.0; layout.dim()];
        // The state always has 29 joints and the buffer has the layout's size.
        let _ = layout.compute(&self.kinematic_frame(), &mut out);
        out
    }
}

/// Why the library could not be built or queried.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A clip or config could not be read.
    #[error("{0}")]
    Load(String),
    /// A clip does not fit the library (joint order, fps, frames).
    #[error("clip {clip}: {reason}")]
    Clip {
        /// Clip name.
        clip: String,
        /// What is wrong.
        reason: String,
    },
    /// A query named something that does not exist.
    #[error("{0}")]
    Query(String),
}

/// The motion library.
#[derive(Debug, Clone)]
pub struct MotionLib {
    clips: Vec<LibClip>,
    skills: Vec<Skill>,
    options: LibraryOptions,
}

/// One clip to add to a library.
#[derive(Debug, Clone)]
pub struct ClipSpec {
    /// The clip.
    pub clip: Clip,
    /// Skill name.
    pub skill: String,
    /// Sampling weight.
    pub weight: f32,
    /// RSI skipped range (data frames).
    pub rsi_skipped_range: Option<(f32, f32)>,
    /// Re-grounding rule.
    pub grounding: Grounding,
}

impl MotionLib {
    /// Builds a library from clips; checks joint order (G1, `joint_id.txt` order), fps and that
    /// every clip has at least two frames.
    pub fn new(specs: Vec<ClipSpec>, options: LibraryOptions) -> Result<Self, LibraryError> {
        let joints = g1_joint_names();
        let mut skills: Vec<Skill> = Vec::new();
        let mut clips = Vec::new();
        for spec in specs {
            let c = &spec.clip;
            let bad = |reason: String| LibraryError::Clip { clip: c.name.clone(), reason };
            c.validate().map_err(|e| bad(e.reason))?;
            crate::joints::check_joint_order(&c.joint_names, &joints)
                .map_err(|e| bad(format!("joint order: {e}")))?;
            if (c.fps - options.fps).abs() > 1e-4 * options.fps {
                return Err(bad(format!("fps {} Hz, the library expects {} Hz", c.fps, options.fps)));
            }
            if c.frames() < 2 {
                return Err(bad("needs at least two frames".into()));
            }
            if NUM_END_EFFECTORS > c.body_names.len() {
                return Err(bad(format!(
                    "{} bodies, the features need {NUM_END_EFFECTORS}",
                    c.body_names.len()
                )));
            }
            if let Some((lo, _)) = spec.rsi_skipped_range
                && lo <= 0.0
            {
                return Err(bad(format!("rsi_skipped_range starts at {lo}: no RSI time would remain")));
            }
            if !(spec.weight.is_finite() && spec.weight >= 0.0) {
                return Err(bad(format!("weight {} is not a finite non-negative number", spec.weight)));
            }
            let skill = match skills.iter().position(|s| s.name == spec.skill) {
                Some(i) => i,
                None => {
                    skills.push(Skill { name: spec.skill.clone(), clips: Vec::new() });
                    skills.len() - 1
                }
            };
            skills[skill].clips.push(clips.len());
            clips.push(LibClip {
                lin_vel: linear_velocity(c),
                ang_vel: angular_velocity(c, options.ang_vel),
                clip: spec.clip,
                skill,
                weight: spec.weight,
                rsi_skipped_range: spec.rsi_skipped_range,
                grounding: spec.grounding,
            });
        }
        if clips.is_empty() {
            return Err(LibraryError::Load("the library has no clips".into()));
        }
        Ok(Self { clips, skills, options })
    }

    /// Loads every clip of a YAML skill config (`.pt` files are imported with the release's
    /// object rules; canonical `.clip.npz` files are read and checked), with the release's
    /// re-grounding rule per skill.
    pub fn from_skill_config(config: &SkillConfig, options: LibraryOptions) -> Result<Self, LibraryError> {
        let mut specs = Vec::new();
        for skill in &config.skills {
            for entry in &skill.clips {
                let clip = load_clip(
                    &entry.file,
                    Some(&skill.name),
                    Some(options.fps),
                    options.stand_up_absolute_base_height,
                )?;
                specs.push(ClipSpec {
                    clip,
                    skill: skill.name.clone(),
                    weight: entry.weight,
                    rsi_skipped_range: entry.rsi_skipped_range,
                    grounding: Grounding::release_for_skill(&skill.name),
                });
            }
        }
        Self::new(specs, options)
    }

    /// The options in effect.
    pub fn options(&self) -> &LibraryOptions {
        &self.options
    }

    /// Number of clips.
    pub fn num_clips(&self) -> usize {
        self.clips.len()
    }

    /// Clip `i` with its derived tracks.
    pub fn lib_clip(&self, i: usize) -> &LibClip {
        &self.clips[i]
    }

    /// Every clip, in load order.
    pub fn clips(&self) -> &[LibClip] {
        &self.clips
    }

    /// The skills, in first-appearance order.
    pub fn skills(&self) -> &[Skill] {
        &self.skills
    }

    /// Index of the skill called `name`.
    pub fn skill_index(&self, name: &str) -> Result<usize, LibraryError> {
        self.skills.iter().position(|s| s.name == name).ok_or_else(|| {
            let known: Vec<&str> = self.skills.iter().map(|s| s.name.as_str()).collect();
            LibraryError::Query(format!("no skill {name:?} in the library (skills: {known:?})"))
        })
    }

    /// Duration of clip `i` in seconds.
    pub fn duration(&self, i: usize) -> f32 {
        self.clips[i].clip.duration()
    }

    /// Draws a clip of `skill` with probability ∝ its weight (all clips when `skill` is `None`).
    pub fn sample_clip<R: Rng + ?Sized>(&self, rng: &mut R, skill: Option<usize>) -> usize {
        let pool: Vec<usize> = match skill {
            Some(s) => self.skills[s].clips.clone(),
            None => (0..self.clips.len()).collect(),
        };
        let total: f32 = pool.iter().map(|&i| self.clips[i].weight).sum();
        if total <= 0.0 {
            return pool[rng.random_range(0..pool.len())];
        }
        let mut x = rng.random::<f32>() * total;
        for &i in &pool {
            x -= self.clips[i].weight;
            if x < 0.0 {
                return i;
            }
        }
        pool[pool.len() - 1]
    }

    /// Draws an RSI time (seconds) in clip `i`: uniform phase × (frames − 1), rejected and redrawn
    /// inside `rsi_skipped_range` when the options honour it.
    pub fn sample_time<R: Rng + ?Sized>(&self, rng: &mut R, i: usize) -> f32 {
        let c = &self.clips[i];
        let last = (c.clip.frames() - 1) as f32;
        let (lo, hi) = match (self.options.honour_rsi_skipped_range, c.rsi_skipped_range) {
            (true, Some(r)) => r,
            _ => return rng.random::<f32>() * last / c.clip.fps,
        };
        // Draw directly from the allowed set [0, lo) ∪ (hi, last] (equivalent to rejection).
        let below = lo.min(last);
        let above = (last - hi).max(0.0);
        let x = rng.random::<f32>() * (below + above);
        let frame = if x < below { x } else { hi + (x - below) };
        frame / c.clip.fps
    }

    /// The interpolated state of clip `i` at `time` seconds (clamped to the clip), with heights
    /// re-grounded by the clip's rule when `ground` is set.
    pub fn state(&self, i: usize, time: f32, ground: bool) -> MotionState {
        let c = &self.clips[i];
        let clip = &c.clip;
        let s = sample_frame(clip, time * clip.fps, self.options.quat_interp);
        let (i0, i1, a) = bracket(clip.frames(), s.frame);
        let lerp3 = |p: Vec3, q: Vec3| p + (q - p) * a;
        let mut root_pos = s.root_pos;
        let mut object = s.object.map(|(pos, rot)| ObjectPose { pos, rot });
        let mut end_effectors = [Vec3::zeros(); NUM_END_EFFECTORS];
        for (e, off) in end_effectors.iter_mut().zip(&s.body_offsets) {
            *e = root_pos + off;
        }
        if let (true, Grounding::AnkleClearance { clearance }) = (ground, c.grounding) {
            let dz = -(root_pos.z - s.base_height) + clearance;
            root_pos.z += dz;
            end_effectors.iter_mut().for_each(|e| e.z += dz);
            if let Some(o) = object.as_mut() {
                o.pos.z += dz;
            }
        }
        MotionState {
            clip: i,
            time: s.frame / clip.fps,
            root_pos,
            root_rot: s.root_rot,
            lin_vel: lerp3(c.lin_vel[i0], c.lin_vel[i1]),
            ang_vel: lerp3(c.ang_vel[i0], c.ang_vel[i1]),
            base_height: s.base_height,
            joint_pos: s.joint_pos,
            joint_vel: s.joint_vel,
            end_effectors,
            object,
            object_kind: clip.object.as_ref().map(|o| o.kind),
        }
    }

    /// Per-frame features of clip `i` in `layout` at the data rate, `frames × dim`, computed from
    /// the stored frames (not interpolated).
    pub fn frame_features(&self, i: usize, layout: &AmpLayout) -> Vec<f32> {
        let frames = self.clips[i].clip.frames();
        let fps = self.clips[i].clip.fps;
        let mut out = Vec::with_capacity(frames * layout.dim());
        for k in 0..frames {
            out.extend(self.state(i, k as f32 / fps, false).features(layout));
        }
        out
    }
}

/// Reads a clip file: a released `.pt` (imported with the release's rules, `skill` as label) or a
/// canonical `.clip.npz` (checked for the G1 joint order and, if given, `fps`).
pub fn load_clip_file(path: &Path, skill: Option<&str>, fps: Option<f32>) -> Result<Clip, LibraryError> {
    load_clip(path, skill, fps, false)
}

fn load_clip(
    path: &Path,
    skill: Option<&str>,
    fps: Option<f32>,
    absolute_base_height: bool,
) -> Result<Clip, LibraryError> {
    let is_npz = path.extension().is_some_and(|e| e == "npz");
    if is_npz {
        let expect = Expect { joint_names: Some(g1_joint_names()), fps };
        return read_clip(path, &expect).map_err(|e| LibraryError::Load(e.to_string()));
    }
    let archive = crate::pt::read_pt(path).map_err(|e| LibraryError::Load(e.to_string()))?;
    let rule = match ObjectRule::detect(&archive) {
        ObjectRule::StandUpChair(r) => ObjectRule::StandUpChair(StandUpRule { absolute_base_height, ..r }),
        other => other,
    };
    let opts =
        ImportOptions { skill: skill.map(str::to_owned), rule: Some(rule), ..ImportOptions::default() };
    clip_from_pt(&archive, &opts).map_err(|e| LibraryError::Load(e.to_string()))
}
