//! The lie_down task rewards: r_loco (walk to the bed, the kit's [`ApproachReward`]), r_sit (sit
//! on its edge, the kit's [`SeatReward`]) and r_lie (lie down face up along it), paper and
//! release forms.
//!
//! Paper (appendix "Sit Down and Lie Down"):
//! - r_lie = r_sit while the robot has not sat, and once it has (‖p_o,xy − p_b,xy‖ < 0.3 and
//!   Δz < 0.05, [`crate::stage::StageRule`]): 3.0 + 0.5·exp(−0.75|D_z·D_b|) +
//!   0.5·exp(−2|Δθ(d⊥_o, d†)|), with D_b the pelvis up axis, d⊥_o the bed's long axis and d† the
//!   horizontal head-to-pelvis direction. Logged as two terms: `sit` (r_sit, then 3.0) and `lie`
//!   (0, then the two lying terms).
//! - **The printed cases read inverted**: the equation gives r_sit *when* the stage condition
//!   holds and the lying reward otherwise, so a robot anywhere away from the bed earns 3.0 + the
//!   lying terms and one on the bed earns r_sit: it rewards staying off the bed
//!   (`the_literal_cases_reward_staying_off_the_bed`). The default implements the stated
//!   intent ("once the robot has successfully sat on the bed, we introduce an additional
//!   reward") with the stage latched for the rest of the episode ([`LieCase::Intent`]);
//!   [`LieCase::Literal`] keeps the printed cases on the printed, per-step condition.
//! - r_sit's "bed orientation" d_o is the direction a seated robot faces: the bed's +y (the
//!   lieDown clips approach from that side and sit facing it; their body then lies along +x,
//!   which makes d⊥_o the long axis the paper's direction term needs).
//!
//! Release (spec §4.4): loco_task saturates at 2.0 within 1.5 m; sitDown_task has near distance
//! 1.5 m, F weight 0.2 and the +x heading, and is held at its maximum 3.2 once the sit counter
//! exceeds 50; lieDown_task = 0.5·exp(−0.75·max(0, ẑ_body·ẑ)) + 0.5·exp(−2·max(0, 0.5 −
//! (p_pc − p_head)·x̂_bed)) after that.

use crate::scene::{BED, bed_seat};
use crate::stage::LYING;
use physhsi_core::task::kit::approach::{ApproachConfig, ApproachReward};
use physhsi_core::task::kit::forms::yaw_error;
pub use physhsi_core::task::kit::forms::{RewardForm, YawError};
pub use physhsi_core::task::kit::seat::HeightTerm;
use physhsi_core::task::kit::seat::{SeatConfig, SeatReward};
use physhsi_core::task::{Reward, RewardGroup, Snapshot};
use physhsi_math::Vec3;
use serde::{Deserialize, Serialize};

/// Which of r_lie's cases applies when.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LieCase {
    /// r_sit until the robot has sat on the bed, the lying reward from then on.
    Intent,
    /// As printed: r_sit while the printed condition holds on this step, the lying reward
    /// whenever it does not.
    Literal,
}

/// The printed condition's thresholds: horizontal pelvis–bed distance and signed Δz (m).
const PRINTED_DISTANCE: f32 = 0.3;
const PRINTED_HEIGHT: f32 = 0.05;

/// Parameters of the three task terms (`[task.rewards]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LieRewardConfig {
    /// Paper or release formulas.
    pub form: RewardForm,
    /// r_lie's cases (paper formulas; the release's stages are always latched).
    pub case: LieCase,
    /// r_sit's height-term form (paper formulas only).
    pub height_term: HeightTerm,
    /// Yaw-error form (paper formulas only; the release always wraps).
    pub yaw_error: YawError,
    /// Target walking speed toward the bed (0.85 m/s).
    pub target_speed: f32,
    /// Distance below which locomotion is done and sitting is rewarded (paper 0.7 m; release
    /// 1.5).
    pub near_distance: f32,
    /// Weight of the release's F term in r_sit (0.2; the paper has none).
    pub far_weight: f32,
    /// Weight of r_loco.
    pub loco_weight: f32,
    /// Weight of r_sit.
    pub sit_weight: f32,
    /// Weight of the lying terms.
    pub lie_weight: f32,
}

impl LieRewardConfig {
    /// Paper formulas with the intent fixes.
    pub fn paper() -> Self {
        Self {
            form: RewardForm::Paper,
            case: LieCase::Intent,
            height_term: HeightTerm::Absolute,
            yaw_error: YawError::Wrapped,
            target_speed: 0.85,
            near_distance: 0.7,
            far_weight: 0.2,
            loco_weight: 1.0,
            sit_weight: 1.0,
            lie_weight: 1.0,
        }
    }

    /// The release's formulas.
    pub fn official() -> Self {
        Self { form: RewardForm::Official, near_distance: 1.5, ..Self::paper() }
    }

    /// r_loco's parameters.
    pub fn approach(&self) -> ApproachConfig {
        ApproachConfig::of_form(self.form, self.yaw_error, self.target_speed, self.near_distance)
    }

    /// r_sit's parameters: a seated robot faces the bed's +y (paper).
    pub fn seat(&self) -> SeatConfig {
        SeatConfig {
            form: self.form,
            height_term: self.height_term,
            yaw_error: self.yaw_error,
            near_distance: self.near_distance,
            far_weight: self.far_weight,
            facing_offset: std::f32::consts::FRAC_PI_2,
        }
    }

    /// Whether the lying reward applies on `s`.
    fn lying(&self, s: &Snapshot) -> bool {
        match (self.form, self.case) {
            (RewardForm::Paper, LieCase::Literal) => !printed_condition(s),
            _ => s.stage >= LYING,
        }
    }
}

/// The paper's printed stage condition on one step, with the base (pelvis) and the signed Δz.
fn printed_condition(s: &Snapshot) -> bool {
    let Some((bed, _)) = bed_seat(s) else { return false };
    (bed - s.base.pos).xy().norm() < PRINTED_DISTANCE && bed.z - s.base.pos.z < PRINTED_HEIGHT
}

/// r_loco toward the bed ([`ApproachReward`]), logged as `loco`.
pub fn loco_reward(cfg: &LieRewardConfig) -> ApproachReward {
    ApproachReward::new("loco", BED, cfg.approach())
}

/// r_sit on the bed's edge until the lying stage, then its maximum (paper 3.0, release 3.2).
#[derive(Debug, Clone)]
pub struct BedSitReward {
    seat: SeatReward,
    cfg: LieRewardConfig,
}

impl BedSitReward {
    /// The term with `cfg`, logged as `sit`.
    pub fn new(cfg: &LieRewardConfig) -> Self {
        Self { seat: SeatReward::new("sit", bed_seat, cfg.seat()), cfg: cfg.clone() }
    }
}

impl Reward for BedSitReward {
    fn name(&self) -> &str {
        "sit"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        if self.cfg.lying(s) { self.seat.max_value() } else { self.seat.compute(s) }
    }
}

/// The lying terms: face up, body along the bed (0 before the lying stage).
#[derive(Debug, Clone)]
pub struct LieReward {
    cfg: LieRewardConfig,
}

impl LieReward {
    /// The term with `cfg`, logged as `lie`.
    pub fn new(cfg: &LieRewardConfig) -> Self {
        Self { cfg: cfg.clone() }
    }
}

impl Reward for LieReward {
    fn name(&self) -> &str {
        "lie"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let Some((_, bed_yaw)) = bed_seat(s) else { return 0.0 };
        if !self.cfg.lying(s) {
            return 0.0;
        }
        match self.cfg.form {
            RewardForm::Paper => lie_paper(self.cfg.yaw_error, s, bed_yaw),
            RewardForm::Official => lie_release(s, bed_yaw),
        }
    }
}

/// The paper's lying terms: 0.5·exp(−0.75|D_z·D_b|) + 0.5·exp(−2|Δθ(d⊥_o, d†)|), D_b the pelvis
/// up axis, d⊥_o the bed's +x (heading `bed_yaw`), d† the horizontal head-to-pelvis direction.
fn lie_paper(kind: YawError, s: &Snapshot, bed_yaw: f32) -> f32 {
    let up_body = s.base.rot * Vec3::z();
    let to_base = (s.base.pos - s.links.head.pos).xy();
    let err = yaw_error(kind, bed_yaw, to_base.y.atan2(to_base.x));
    0.5 * (-0.75 * up_body.z.abs()).exp() + 0.5 * (-2.0 * err.abs()).exp()
}

/// The release's lieDown_task: 0.5·exp(−0.75·max(0, ẑ_body·ẑ)) + 0.5·exp(−2·max(0, 0.5 −
/// (p_pc − p_head)·x̂_bed)), x̂_bed the bed's +x (heading `bed_yaw`).
fn lie_release(s: &Snapshot, bed_yaw: f32) -> f32 {
    let up_body = s.base.rot * Vec3::z();
    let bed_x = Vec3::new(bed_yaw.cos(), bed_yaw.sin(), 0.0);
    let along = (s.links.pelvis_contact.pos - s.links.head.pos).dot(&bed_x);
    0.5 * (-0.75 * up_body.z.max(0.0)).exp() + 0.5 * (-2.0 * (0.5 - along).max(0.0)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_bed;
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    use physhsi_core::task::test_support::resting_snapshot;
    use std::f32::consts::PI;

    fn close(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-4, "{a} != {b}");
    }

    /// Lying face up on a bed whose point is the origin at 0.4 m, +x = world −x (yaw π, as the
    /// clips): pelvis at the lying spot 6 cm above the surface, its forward axis up, the head
    /// 0.45 m toward world +x; `stage` reached.
    fn lying(stage: u32) -> Snapshot {
        let mut s = test_bed(resting_snapshot(), Vec3::new(0.0, 0.0, 0.4), PI);
        let r = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
        s.base.rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        s.base.pos = Vec3::new(0.2, 0.0, 0.46);
        s.links.head.pos = Vec3::new(0.65, 0.0, 0.46);
        s.links.pelvis_contact.pos = s.base.pos + s.base.rot * Vec3::new(0.0, 0.0, -0.15);
        s.stage = stage;
        s
    }

    /// Standing upright at the origin facing +x, 0.6 m in front of the sitting side of a bed
    /// whose point is at (0, 0.6, 0.4) with +x = world −x (its +y, the sitting side, is world
    /// −y: toward the robot).
    fn standing_near() -> Snapshot {
        test_bed(resting_snapshot(), Vec3::new(0.0, 0.6, 0.4), PI)
    }

    fn total(cfg: &LieRewardConfig, s: &Snapshot) -> f32 {
        BedSitReward::new(cfg).compute(s) + LieReward::new(cfg).compute(s)
    }

    #[test]
    fn lying_terms_match_the_paper_and_the_release_by_hand() {
        let paper = LieRewardConfig::paper();
        let s = lying(LYING);
        // Up axis horizontal: 0.5·e⁰; head→pelvis along the bed's +x: 0.5·e⁰; sit held at 3.0.
        close(LieReward::new(&paper).compute(&s), 1.0);
        close(BedSitReward::new(&paper).compute(&s), 3.0);
        let release = LieRewardConfig::official();
        // (p_pc − p_head)·x̂ = 0.6 ≥ 0.5: saturated; the sit term is held at 0.2 + 3 = 3.2.
        close(LieReward::new(&release).compute(&s), 1.0);
        close(BedSitReward::new(&release).compute(&s), 3.2);
        // Tilted 30° up from lying and turned 20° off the bed axis, head 0.45 m away.
        let mut t = s.clone();
        let tilt = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 20f32.to_radians())
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), -30f32.to_radians());
        t.base.rot = tilt * s.base.rot;
        let spine = t.base.rot * Vec3::z();
        t.links.head.pos = t.base.pos + 0.45 * spine;
        t.links.pelvis_contact.pos = t.base.pos - 0.15 * spine;
        let up_z = spine.z;
        let d = (t.base.pos - t.links.head.pos).xy();
        let err = physhsi_math::wrap_angle(PI - d.y.atan2(d.x));
        let want_paper = 0.5 * (-0.75 * up_z.abs()).exp() + 0.5 * (-2.0 * err.abs()).exp();
        close(LieReward::new(&paper).compute(&t), want_paper);
        let along = (t.links.pelvis_contact.pos - t.links.head.pos).dot(&Vec3::new(-1.0, 0.0, 0.0));
        let want_release = 0.5 * (-0.75 * up_z.max(0.0)).exp() + 0.5 * (-2.0 * (0.5 - along).max(0.0)).exp();
        close(LieReward::new(&release).compute(&t), want_release);
        assert!(along < 0.5 && up_z > 0.4, "the case exercises both release terms: {along} {up_z}");
    }

    #[test]
    fn before_the_lying_stage_the_sit_term_is_r_sit_and_the_lie_term_zero() {
        let paper = LieRewardConfig::paper();
        let s = standing_near();
        assert_eq!(LieReward::new(&paper).compute(&s), 0.0);
        // r_sit by hand: ‖p_o − p_b‖ = √(0.6² + 0.4²); |Δz| = 0.4; the bed's +y faces −π/2,
        // the robot 0: Δθ = π/2.
        let want = (-3.0 * 0.52f32.sqrt()).exp() + (-2.0f32).exp() + (-0.75 * PI / 2.0).exp();
        close(BedSitReward::new(&paper).compute(&s), want);
        // The release: F = 1 − 0.6/1.5 with weight 0.2, the pelvis-contact point (0.15 m below
        // the pelvis) 0.65 m from the point, no height term beyond 0.3 m, the bed's +x (π)
        // against the robot's heading 0.
        let release = LieRewardConfig::official();
        let want = 0.2 * (1.0 - 0.6 / 1.5) + (-3.0 * 0.4225f32.sqrt()).exp() + (-0.75 * PI).exp();
        close(BedSitReward::new(&release).compute(&s), want);
    }

    /// The brief's check: the intent rewards lying on the bed over standing beside it; the
    /// printed cases reward a robot standing away from the bed over one lying on it.
    #[test]
    fn the_intent_rewards_lying_and_the_literal_cases_reward_staying_off_the_bed() {
        let intent = LieRewardConfig::paper();
        assert!(total(&intent, &lying(LYING)) > total(&intent, &standing_near()) + 3.0);
        let literal = LieRewardConfig { case: LieCase::Literal, ..LieRewardConfig::paper() };
        // Stage memory does not matter to the literal form: the printed condition holds on the
        // bed (0.2 m, Δz = −0.06 < 0.05), so lying earns r_sit; standing 0.6 m away fails it
        // and earns 3.0 + the lying terms.
        let (on_bed, away) = (total(&literal, &lying(0)), total(&literal, &standing_near()));
        assert!(away > 3.0 && on_bed < 2.0 && away > on_bed, "away {away}, on the bed {on_bed}");
        assert_eq!(total(&literal, &lying(0)), total(&literal, &lying(LYING)));
    }

    #[test]
    fn loco_saturates_within_the_near_distance() {
        // The term aims at the box's centre, 0.15 m beyond the point (0.55 m away here).
        let s = test_bed(resting_snapshot(), Vec3::new(0.0, 0.4, 0.4), PI);
        close(loco_reward(&LieRewardConfig::paper()).compute(&s), 1.5);
        // The release saturates within 1.5 m at 2.0.
        let far = test_bed(resting_snapshot(), Vec3::new(1.2, 0.0, 0.4), PI);
        close(loco_reward(&LieRewardConfig::official()).compute(&far), 2.0);
        assert!(loco_reward(&LieRewardConfig::paper()).compute(&far) < 1.5);
    }
}
