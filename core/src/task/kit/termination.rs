//! The release's early-termination test of the chair, bed and locomotion tasks (spec §1,
//! "Terminations"): the pelvis tilts too far, or drops too low.

use crate::task::{Snapshot, Termination};
use physhsi_math::euler_xyz;
use serde::{Deserialize, Serialize};

/// Tilt and height limits of the pelvis (`[task.termination]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UprightLimits {
    /// |roll| above this ends the episode (release 0.5 rad).
    pub max_roll: f32,
    /// Centre of the allowed pitch band (release 0.25 rad: the band is (−0.6, 1.1)).
    pub pitch_centre: f32,
    /// Half width of the allowed pitch band (release 0.85 rad).
    pub pitch_half_range: f32,
    /// A pelvis below this height ends the episode (release: sitdown 0.28 m, liedown 0.25,
    /// standup 0.3, styleloco 0.35).
    pub min_pelvis_height: f32,
}

impl UprightLimits {
    /// The release's tilt band with the task's pelvis height limit.
    pub fn release(min_pelvis_height: f32) -> Self {
        Self { max_roll: 0.5, pitch_centre: 0.25, pitch_half_range: 0.85, min_pelvis_height }
    }

    /// Whether the pelvis of `s` has tilted out of the band (`"tilt"`).
    pub fn tilted(&self, s: &Snapshot) -> Option<Termination> {
        let (roll, pitch, _) = euler_xyz(&s.base.rot);
        (roll.abs() > self.max_roll || (pitch - self.pitch_centre).abs() > self.pitch_half_range)
            .then_some("tilt")
    }

    /// Whether the pelvis of `s` is too low (`"pelvis_low"`).
    pub fn too_low(&self, s: &Snapshot) -> Option<Termination> {
        (s.base.pos.z < self.min_pelvis_height).then_some("pelvis_low")
    }

    /// The tilt test, then the height test.
    pub fn check(&self, s: &Snapshot) -> Option<Termination> {
        self.tilted(s).or_else(|| self.too_low(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use physhsi_math::Quat;

    fn pitched(pitch: f32) -> Snapshot {
        let mut s = resting_snapshot();
        s.base.rot = Quat::from_euler_angles(0.0, pitch, 0.0);
        s
    }

    /// The release's band: pitch in (−0.6, 1.1), |roll| ≤ 0.5, pelvis ≥ the task's height.
    #[test]
    fn the_release_band_and_height_limit() {
        let l = UprightLimits::release(0.28);
        assert_eq!(l.check(&resting_snapshot()), None);
        assert_eq!(l.check(&pitched(1.05)), None);
        assert_eq!(l.check(&pitched(1.15)), Some("tilt"));
        assert_eq!(l.check(&pitched(-0.55)), None);
        assert_eq!(l.check(&pitched(-0.65)), Some("tilt"));
        let mut rolled = resting_snapshot();
        rolled.base.rot = Quat::from_euler_angles(0.55, 0.0, 0.0);
        assert_eq!(l.check(&rolled), Some("tilt"));
        let mut low = resting_snapshot();
        low.base.pos.z = 0.27;
        assert_eq!(l.check(&low), Some("pelvis_low"));
        assert_eq!(l.tilted(&low), None);
    }
}
