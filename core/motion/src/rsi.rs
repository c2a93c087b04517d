//! Reference state initialisation (paper §III-B, spec §5): draw a skill by the task's
//! `skill_init_prob`, a clip of that skill ∝ its weight, a time (honouring
//! `rsi_skipped_range` per the library options), and return the re-grounded robot and object
//! state there. The hybrid choice (RSI vs. default reset), joint noise and the release's
//! replacement of the root velocity by U(±0.2) belong to the task, which receives the reference
//! values here unchanged.

use rand::Rng;

use crate::library::{LibraryError, MotionLib, MotionState};
use crate::pt::PtArchive;

/// A sampled RSI state.
#[derive(Debug, Clone, PartialEq)]
pub struct RsiState {
    /// Index of the drawn skill.
    pub skill: usize,
    /// The state (re-grounded by the clip's rule).
    pub state: MotionState,
}

/// Draws RSI states with fixed per-skill probabilities.
#[derive(Debug, Clone)]
pub struct RsiSampler {
    skills: Vec<usize>,
    cumulative: Vec<f32>,
}

impl RsiSampler {
    /// `skill_probs`: `(skill name, probability)`, normalised here (the release's
    /// `skill_init_prob`, e.g. carrybox loco 0.8, pickUp 0.2, carryWith 0.2, putDown 0).
    pub fn new(lib: &MotionLib, skill_probs: &[(&str, f32)]) -> Result<Self, LibraryError> {
        let mut skills = Vec::new();
        let mut cumulative = Vec::new();
        let mut acc = 0.0;
        for &(name, p) in skill_probs {
            if !(p.is_finite() && p >= 0.0) {
                return Err(LibraryError::Query(format!(
                    "skill probability {p} of {name:?} is not a finite non-negative number"
                )));
            }
            skills.push(lib.skill_index(name)?);
            acc += p;
            cumulative.push(acc);
        }
        if acc <= 0.0 {
            return Err(LibraryError::Query("RSI skill probabilities sum to zero".into()));
        }
        Ok(Self { skills, cumulative })
    }

    /// Draws one RSI state.
    pub fn sample<R: Rng + ?Sized>(&self, lib: &MotionLib, rng: &mut R) -> RsiState {
        let total = self.cumulative[self.cumulative.len() - 1];
        let x = rng.random::<f32>() * total;
        let k = self.cumulative.partition_point(|&c| c <= x).min(self.skills.len() - 1);
        let skill = self.skills[k];
        let clip = lib.sample_clip(rng, Some(skill));
        let time = lib.sample_time(rng, clip);
        RsiState { skill, state: lib.state(clip, time, true) }
    }
}

/// One of the release's stable sitting poses (`stable_sit_pos/*.pt`, used by stand-up RSI).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StablePose {
    /// Root state: position (3), quaternion xyzw (4), linear velocity (3), angular velocity (3).
    pub root_state: [f32; 13],
    /// Joint positions (29).
    pub joint_pos: Vec<f32>,
    /// Joint velocities (29).
    pub joint_vel: Vec<f32>,
    /// Chair state, same layout as the root state.
    pub chair_state: [f32; 13],
}

impl StablePose {
    /// Reads a pose from a decoded `stable_sit_pos` file.
    pub fn from_pt(archive: &PtArchive) -> Result<Self, String> {
        let p = archive.path.display();
        let get = |key: &str, n: usize| -> Result<Vec<f32>, String> {
            let t = archive.tensor(key).ok_or(format!("{p}: key {key:?} is missing or not a tensor"))?;
            let v = t.to_f32_vec().ok_or(format!("{p}: key {key:?} is not a float tensor"))?;
            if v.len() != n {
                return Err(format!("{p}: key {key:?} has shape {:?}, expected ({n},)", t.shape()));
            }
            Ok(v)
        };
        let arr13 = |v: Vec<f32>| {
            let mut a = [0.0; 13];
            a.copy_from_slice(&v);
            a
        };
        Ok(Self {
            root_state: arr13(get("root_states", 13)?),
            joint_pos: get("dof_pos", 29)?,
            joint_vel: get("dof_vel", 29)?,
            chair_state: arr13(get("chair_states", 13)?),
        })
    }

    /// Reads every `*.pt` in a folder, in file-name order.
    pub fn read_dir(dir: &std::path::Path) -> Result<Vec<Self>, String> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "pt"))
            .collect();
        files.sort();
        files
            .iter()
            .map(|f| crate::pt::read_pt(f).map_err(|e| e.to_string()).and_then(|a| Self::from_pt(&a)))
            .collect()
    }
}
