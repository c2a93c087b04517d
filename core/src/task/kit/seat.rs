//! r_sit: sitting on a platform (a chair seat, a bed's edge), paper and release forms (paper
//! appendix "Sit Down and Lie Down"; release `sitDown_task`, spec §4.3–§4.4).
//!
//! - Paper: r_sit = 0 if d_xy > d_near, else exp(−3‖p_o − p_b‖) + exp(−5(p_o,z − p_b,z)) +
//!   exp(−0.75|Δθ(d_o, d_b)|), with p_o the seat point, p_b the pelvis and d_o the direction a
//!   seated robot faces.
//! - Release: 0 if d_xy > d_near, else w_F·F + exp(−3‖p_pc − p_o‖) + H_s +
//!   exp(−0.75|wrap(ψ − ψ_o)|) with the pelvis-contact point p_pc, F = 1 − d_xy/d_near (1 below
//!   0.3 m), H_s = exp(−5|z_o − z_pc|) only within 0.3 m, ψ_o the heading of the platform's +x;
//!   w_F is 1.0 in sitdown and 0.2 in liedown.
//!
//! Two printed details of the paper contradict its intent; both are implemented as intended with
//! the literal form selectable:
//! - **height term**: as printed, exp(−5(p_o,z − p_b,z)) has no absolute value; since the pelvis
//!   is above the seat, the exponent is positive and grows the higher the pelvis is, so a robot
//!   standing beside the chair (pelvis 0.35 m above the seat) earns e^1.75 ≈ 5.8 while a seated
//!   one earns less — it rewards *not* sitting. The default is exp(−5|p_o,z − p_b,z|), as the
//!   release does ([`HeightTerm::Absolute`]); [`HeightTerm::LiteralSigned`] keeps the printed one.
//! - **yaw error**: Δθ is printed without wrapping ([`super::forms::YawError`]).

use super::forms::{RewardForm, YawError, yaw_error};
use crate::task::{Reward, RewardGroup, Snapshot};
use physhsi_math::{Vec3, heading, wrap_angle};
use serde::{Deserialize, Serialize};

/// How the paper's r_sit height term treats the height difference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeightTerm {
    /// exp(−5|p_o,z − p_b,z|): the intent (and the release).
    Absolute,
    /// exp(−5(p_o,z − p_b,z)) exactly as printed; rewards standing tall next to the chair.
    LiteralSigned,
}

/// Where a task's seat is in a snapshot: the seat point (world) and the heading (rad) of the
/// platform's +x axis, `None` when the scene has no seat.
pub type SeatLocator = fn(&Snapshot) -> Option<(Vec3, f32)>;

/// Horizontal distance within which the release's r_sit gives F = 1 and its height term.
const RELEASE_CONTACT_RADIUS: f32 = 0.3;

/// The parameters of r_sit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeatConfig {
    /// Paper or release formula.
    pub form: RewardForm,
    /// Height-term form (paper formula only; the release always uses |·|).
    pub height_term: HeightTerm,
    /// Yaw-error form (paper formula only; the release always wraps).
    pub yaw_error: YawError,
    /// Horizontal pelvis–seat distance beyond which the term is 0 (paper 0.7 m; release sitdown
    /// 0.7, liedown 1.5).
    pub near_distance: f32,
    /// Weight of the release's F term (sitdown 1.0, liedown 0.2; the paper has none).
    pub far_weight: f32,
    /// The direction a seated robot faces, as an angle (rad) added to the platform's +x heading
    /// (paper formula only; the release compares with the +x heading): 0 for a chair, whose +x is
    /// the facing direction; a bed's sitting direction is across it.
    pub facing_offset: f32,
}

/// r_sit on the seat `locate` finds.
#[derive(Debug, Clone)]
pub struct SeatReward {
    name: String,
    locate: SeatLocator,
    cfg: SeatConfig,
}

impl SeatReward {
    /// The term logged as `name`.
    pub fn new(name: &str, locate: SeatLocator, cfg: SeatConfig) -> Self {
        Self { name: name.into(), locate, cfg }
    }

    /// The largest value the term takes (the release's liedown holds its sit term at it once
    /// the robot has sat): paper 3, release w_F + 3.
    pub fn max_value(&self) -> f32 {
        match self.cfg.form {
            RewardForm::Paper => 3.0,
            RewardForm::Official => self.cfg.far_weight + 3.0,
        }
    }
}

impl Reward for SeatReward {
    fn name(&self) -> &str {
        &self.name
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let Some((seat, seat_yaw)) = (self.locate)(s) else { return 0.0 };
        if (seat - s.base.pos).xy().norm() > self.cfg.near_distance {
            return 0.0;
        }
        match self.cfg.form {
            RewardForm::Paper => seat_paper(&self.cfg, s, seat, seat_yaw + self.cfg.facing_offset),
            RewardForm::Official => seat_release(&self.cfg, s, seat, seat_yaw),
        }
    }
}

/// The paper's r_sit within the near distance: exp(−3‖p_o − p_b‖) + exp(−5|p_o,z − p_b,z|) +
/// exp(−0.75|Δθ(d_o, d_b)|), with the height and yaw-error forms of `cfg`; `facing` is the
/// heading of d_o.
fn seat_paper(cfg: &SeatConfig, s: &Snapshot, seat: Vec3, facing: f32) -> f32 {
    let dz = seat.z - s.base.pos.z;
    let height = match cfg.height_term {
        HeightTerm::Absolute => (-5.0 * dz.abs()).exp(),
        HeightTerm::LiteralSigned => (-5.0 * dz).exp(),
    };
    let err = yaw_error(cfg.yaw_error, facing, heading(&s.base.rot));
    (-3.0 * (seat - s.base.pos).norm()).exp() + height + (-0.75 * err.abs()).exp()
}

/// The release's sitDown_task within the near distance: w_F·F + exp(−3‖p_pc − p_o‖) + H_s +
/// exp(−0.75|wrap(ψ − ψ_o)|), F = 1 − d_xy/d_near (1 below 0.3 m), H_s = exp(−5|z_o − z_pc|)
/// within 0.3 m (else 0); `seat_yaw` is ψ_o, the heading of the platform's +x.
fn seat_release(cfg: &SeatConfig, s: &Snapshot, seat: Vec3, seat_yaw: f32) -> f32 {
    let pc = s.links.pelvis_contact.pos;
    let d_xy = (seat - s.base.pos).xy().norm();
    let far = if d_xy < RELEASE_CONTACT_RADIUS { 1.0 } else { 1.0 - d_xy / cfg.near_distance };
    let height = if d_xy <= RELEASE_CONTACT_RADIUS { (-5.0 * (seat.z - pc.z).abs()).exp() } else { 0.0 };
    let err = wrap_angle(heading(&s.base.rot) - seat_yaw);
    cfg.far_weight * far + (-3.0 * (pc - seat).norm()).exp() + height + (-0.75 * err.abs()).exp()
}
