//! The discriminator's view of the policy: per-frame features of the simulated state, computed by
//! the motion crate's one implementation, and the rolling window of the last t*+1 frames.

use crate::task::Snapshot;
use physhsi_motion::features::{AmpLayout, KinematicFrame, ObjectPose, base_height_above_ankles};
use std::collections::VecDeque;

/// Writes the discriminator features of `s` (with `object` for layouts that include one).
pub fn frame_features(
    layout: &AmpLayout,
    s: &Snapshot,
    object: Option<ObjectPose>,
    out: &mut [f32],
) -> Result<(), String> {
    let frame = KinematicFrame {
        root_pos: s.base.pos,
        root_rot: s.base.rot,
        lin_vel: s.base.lin_vel,
        ang_vel: s.base.ang_vel,
        base_height: base_height_above_ankles(&s.base.pos, &s.links.left_foot.pos, &s.links.right_foot.pos),
        joint_pos: &s.q,
        end_effectors: s.links.end_effectors(),
        object,
        marker: None,
    };
    layout.compute(&frame, out)
}

/// The last `len` feature frames, oldest first.
#[derive(Debug, Clone, PartialEq)]
pub struct AmpWindow {
    frames: VecDeque<Vec<f32>>,
    len: usize,
}

impl AmpWindow {
    /// A window of `len` frames of width `dim`, all zero.
    pub fn new(len: usize, dim: usize) -> Self {
        Self { frames: (0..len).map(|_| vec![0.0; dim]).collect(), len }
    }

    /// Fills every frame with `frame` (episode start: the window never mixes two episodes).
    pub fn fill(&mut self, frame: &[f32]) {
        for f in &mut self.frames {
            f.copy_from_slice(frame);
        }
    }

    /// Appends the newest frame.
    pub fn push(&mut self, frame: &[f32]) {
        if let Some(mut oldest) = self.frames.pop_front() {
            oldest.copy_from_slice(frame);
            self.frames.push_back(oldest);
        }
    }

    /// Writes the flattened window (oldest first) into `out` (length `len · dim`).
    pub fn write(&self, out: &mut [f32]) {
        let dim = out.len() / self.len.max(1);
        for (k, f) in self.frames.iter().enumerate() {
            out[k * dim..(k + 1) * dim].copy_from_slice(f);
        }
    }
}
