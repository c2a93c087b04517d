//! The discriminator's view of the policy: per-frame features of the simulated state, computed by
//! the motion crate's one implementation. The rolling window of the last t*+1 frames is an
//! [`ObsHistory`](crate::observe::ObsHistory) of these frames.

use crate::task::Snapshot;
use physhsi_math::Vec3;
use physhsi_motion::features::{AmpLayout, KinematicFrame, ObjectPose, base_height_above_ankles};

/// Writes the discriminator features of `s` (with `object` for layouts that include one, and
/// the goal `marker` for the stand-up marker switch).
pub fn frame_features(
    layout: &AmpLayout,
    s: &Snapshot,
    object: Option<ObjectPose>,
    marker: Option<Vec3>,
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
        marker,
    };
    layout.compute(&frame, out)
}
