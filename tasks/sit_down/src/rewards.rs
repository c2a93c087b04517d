//! The sit_down task rewards: r_loco (walk to the chair, the kit's [`ApproachReward`]) and r_sit
//! (sit on it, the kit's [`SeatReward`] on the chair's seat), paper and release forms with the
//! intent fixes the kit documents ([`physhsi_core::task::kit::seat`]).
//!
//! Paper (appendix "Sit Down and Lie Down", with r_loco from "Carry Box"):
//! - r_loco = 1.5 if d_xy < 0.7, else 1.0·exp(−5(0.85 − d*·v_xy)²) + 0.5·exp(−0.75|Δθ(d*, d_b)|);
//! - r_sit = 0 if d_xy > 0.7, else exp(−3‖p_o − p_b‖) + exp(−5|p_o,z − p_b,z|) + exp(−0.75|Δθ(d_o, d_b)|).
//!
//! Release (spec §4.3): loco_task uses heading weight 1.0 and saturates at 2.0; sitDown_task =
//! F + exp(−3‖p_pc − p_chair‖) + H_s + exp(−0.75|wrap(ψ − ψ_chair)|) with the pelvis-contact
//! point p_pc, F = 1 − d_xy/0.7 (1 below 0.3 m) and the height term only within 0.3 m.

use physhsi_core::task::Snapshot;
use physhsi_core::task::kit::approach::{ApproachConfig, ApproachReward};
pub use physhsi_core::task::kit::forms::{RewardForm, YawError};
use physhsi_core::task::kit::placement::platform_top;
pub use physhsi_core::task::kit::seat::HeightTerm;
use physhsi_core::task::kit::seat::{SeatConfig, SeatReward};
use physhsi_math::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of the two task terms (`[task.rewards]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SitRewardConfig {
    /// Paper or release formulas.
    pub form: RewardForm,
    /// Height-term form (paper formulas only; the release always uses |·|).
    pub height_term: HeightTerm,
    /// Yaw-error form (paper formulas only; the release always wraps).
    pub yaw_error: YawError,
    /// Target walking speed toward the chair (0.85 m/s).
    pub target_speed: f32,
    /// Distance below which locomotion is done and sitting is rewarded (0.7 m).
    pub near_distance: f32,
    /// Weight of r_loco.
    pub loco_weight: f32,
    /// Weight of r_sit.
    pub sit_weight: f32,
}

impl SitRewardConfig {
    /// Paper formulas with the intent fixes.
    pub fn paper() -> Self {
        Self {
            form: RewardForm::Paper,
            height_term: HeightTerm::Absolute,
            yaw_error: YawError::Wrapped,
            target_speed: 0.85,
            near_distance: 0.7,
            loco_weight: 1.0,
            sit_weight: 1.0,
        }
    }

    /// The release's formulas.
    pub fn official() -> Self {
        Self { form: RewardForm::Official, ..Self::paper() }
    }

    /// r_loco's parameters.
    pub fn approach(&self) -> ApproachConfig {
        ApproachConfig::of_form(self.form, self.yaw_error, self.target_speed, self.near_distance)
    }

    /// r_sit's parameters: the chair's +x is the direction a seated robot faces; the release's
    /// F term has weight 1.
    pub fn seat(&self) -> SeatConfig {
        SeatConfig {
            form: self.form,
            height_term: self.height_term,
            yaw_error: self.yaw_error,
            near_distance: self.near_distance,
            far_weight: 1.0,
            facing_offset: 0.0,
        }
    }
}

/// r_loco toward the chair ([`ApproachReward`]), logged as `loco`.
pub fn loco_reward(cfg: &SitRewardConfig) -> ApproachReward {
    ApproachReward::new("loco", CHAIR, cfg.approach())
}

/// The chair's seat: the top-surface centre of its platform and its heading.
fn chair_seat(s: &Snapshot) -> Option<(Vec3, f32)> {
    platform_top(s, CHAIR)
}

/// r_sit on the chair ([`SeatReward`]), logged as `sit`.
pub fn sit_reward(cfg: &SitRewardConfig) -> SeatReward {
    SeatReward::new("sit", chair_seat, cfg.seat())
}

/// Name of the chair object in the scene.
pub const CHAIR: &str = "chair";

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_core::task::{ObjectSnapshot, Pose, Reward};
    use physhsi_math::Quat;

    /// A chair whose seat surface is at (x, y, seat_z), facing +x.
    fn with_chair(mut s: Snapshot, x: f32, y: f32, seat_z: f32) -> Snapshot {
        let half = Vec3::new(0.2, 0.2, 0.01);
        s.objects.push(ObjectSnapshot {
            name: CHAIR.into(),
            pose: Pose::new(Vec3::new(x, y, seat_z - half.z), Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: half,
            enabled: true,
        });
        s
    }

    fn close(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-4, "{a} != {b}");
    }

    /// r_loco itself is tested in the kit; here: it walks toward the chair.
    #[test]
    fn loco_saturates_near_the_chair() {
        let s = with_chair(resting_snapshot(), 0.5, 0.0, 0.45);
        close(loco_reward(&SitRewardConfig::paper()).compute(&s), 1.5);
        close(loco_reward(&SitRewardConfig::official()).compute(&s), 2.0);
    }

    #[test]
    fn sit_is_zero_beyond_the_near_distance() {
        let s = with_chair(resting_snapshot(), 0.8, 0.0, 0.45);
        assert_eq!(sit_reward(&SitRewardConfig::paper()).compute(&s), 0.0);
        assert_eq!(sit_reward(&SitRewardConfig::official()).compute(&s), 0.0);
    }

    #[test]
    fn sit_near_the_chair_matches_the_paper_formula() {
        // Pelvis at (0, 0, 0.8); seat centre 0.3 m ahead at height 0.45; headings equal.
        let s = with_chair(resting_snapshot(), 0.3, 0.0, 0.45);
        let dist = (0.3f32 * 0.3 + 0.35 * 0.35).sqrt();
        let want = (-3.0 * dist).exp() + (-5.0f32 * 0.35).exp() + 1.0;
        close(sit_reward(&SitRewardConfig::paper()).compute(&s), want);
    }

    /// The brief's check: which height form rewards sitting. A robot standing next to the chair
    /// (pelvis 0.35 m above the seat) against one seated on it (pelvis 0.1 m above the seat).
    #[test]
    fn the_absolute_height_term_rewards_sitting_and_the_literal_one_rewards_standing() {
        let seat_z = 0.45;
        let standing = with_chair(resting_snapshot(), 0.3, 0.0, seat_z); // pelvis z 0.8
        let mut seated = with_chair(resting_snapshot(), 0.0, 0.0, seat_z);
        seated.base.pos.z = seat_z + 0.1;
        let absolute = sit_reward(&SitRewardConfig::paper());
        let literal = sit_reward(&SitRewardConfig {
            height_term: HeightTerm::LiteralSigned,
            ..SitRewardConfig::paper()
        });
        assert!(absolute.compute(&seated) > absolute.compute(&standing));
        assert!(literal.compute(&standing) > literal.compute(&seated));
        // The literal height term alone: e^{1.75} ≈ 5.75 standing against e^{0.5} ≈ 1.65 seated.
        let lit_height_standing = literal.compute(&standing) - ((-3.0 * (0.3f32.hypot(0.35))).exp() + 1.0);
        close(lit_height_standing, 1.75f32.exp());
        // The release, which measures at the pelvis-contact point, also rewards sitting.
        let release = sit_reward(&SitRewardConfig::official());
        let mut seated_release = seated.clone();
        seated_release.links.pelvis_contact.pos = seated.base.pos - Vec3::new(0.0, 0.0, 0.1);
        let mut standing_release = standing.clone();
        standing_release.links.pelvis_contact.pos = standing.base.pos - Vec3::new(0.0, 0.0, 0.15);
        assert!(release.compute(&seated_release) > release.compute(&standing_release));
    }

    #[test]
    fn sit_release_form_matches_spec_4_3() {
        // d_xy = 0.2 (< 0.3): F = 1, height term active. Pelvis contact 0.05 above the seat.
        let mut s = with_chair(resting_snapshot(), 0.2, 0.0, 0.45);
        s.base.pos.z = 0.65;
        s.links.pelvis_contact.pos = Vec3::new(0.0, 0.0, 0.5);
        let yaw = 0.4f32;
        s.base.rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let dist = (0.2f32 * 0.2 + 0.05 * 0.05).sqrt();
        let want = 1.0 + (-3.0 * dist).exp() + (-5.0f32 * 0.05).exp() + (-0.75 * yaw).exp();
        close(sit_reward(&SitRewardConfig::official()).compute(&s), want);
        // d_xy = 0.5: F = 1 − 0.5/0.7, no height term.
        let mut far = with_chair(resting_snapshot(), 0.5, 0.0, 0.45);
        far.links.pelvis_contact.pos = Vec3::new(0.0, 0.0, 0.5);
        let dist = (0.5f32 * 0.5 + 0.05 * 0.05).sqrt();
        let want = (1.0 - 0.5 / 0.7) + (-3.0 * dist).exp() + 1.0;
        close(sit_reward(&SitRewardConfig::official()).compute(&far), want);
    }

    #[test]
    fn the_wrapped_yaw_error_treats_headings_across_pi_as_close() {
        // Robot facing 179°, chair facing −179°: 2° apart. Wrapped ≈ 0.035 rad, literal ≈ 6.25.
        let mut s = with_chair(resting_snapshot(), -0.3, 0.0, 0.45);
        s.base.rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 179f32.to_radians());
        s.objects[0].pose.rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -179f32.to_radians());
        let wrapped = sit_reward(&SitRewardConfig::paper()).compute(&s);
        let literal =
            sit_reward(&SitRewardConfig { yaw_error: YawError::Literal, ..SitRewardConfig::paper() })
                .compute(&s);
        let yaw_term_wrapped = (-0.75 * 2f32.to_radians()).exp();
        let yaw_term_literal = (-0.75 * (358f32).to_radians()).exp();
        close(wrapped - literal, yaw_term_wrapped - yaw_term_literal);
        assert!(wrapped > literal + 0.9);
    }
}
