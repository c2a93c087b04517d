//! r_loco: walking toward a named scene object (paper appendix "Carry Box", used by every
//! object task; release `loco_task`, spec §4.3).
//!
//! - Paper: r_loco = 1.5 if d_xy < d_near, else exp(−5(v* − d*·v_xy)²) + 0.5·exp(−0.75|Δθ(d*, d_b)|);
//! - Release: the heading weight is 1.0 and the saturated value 2.0; Δθ is always wrapped.
//!
//! The weights are [`ApproachWeights`]: stand-up's r_loco_tar uses 0.5 / 0.5 in the paper.
//!
//! d* is the horizontal unit direction from the pelvis to the object, v* the target speed, d_b
//! the robot's heading and d_xy the horizontal pelvis–object distance.

use super::forms::{RewardForm, YawError, yaw_error};
use crate::task::{Reward, RewardGroup, Snapshot};
use physhsi_math::heading;

/// The weights of r_loco's two terms and its value near the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachWeights {
    /// Weight of the speed term exp(−5(v* − d*·v_xy)²).
    pub speed: f32,
    /// Weight of the heading term exp(−0.75|Δθ|).
    pub heading: f32,
    /// The value within the near distance.
    pub saturated: f32,
}

impl ApproachWeights {
    /// The chair, bed and box tasks' r_loco: paper 1.0 / 0.5, 1.5 near; release 1.0 / 1.0,
    /// 2.0 near.
    pub fn of_form(form: RewardForm) -> Self {
        match form {
            RewardForm::Paper => Self { speed: 1.0, heading: 0.5, saturated: 1.5 },
            RewardForm::Official => Self { speed: 1.0, heading: 1.0, saturated: 2.0 },
        }
    }
}

/// The parameters of r_loco.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachConfig {
    /// Paper or release formula (the release always wraps the yaw error).
    pub form: RewardForm,
    /// Term weights and the near value.
    pub weights: ApproachWeights,
    /// Yaw-error convention of the paper formula (the release always wraps).
    pub yaw_error: YawError,
    /// Target walking speed toward the object v* (paper 0.85 m/s).
    pub target_speed: f32,
    /// Distance below which the approach is done and the term saturates (paper 0.7 m).
    pub near_distance: f32,
}

impl ApproachConfig {
    /// r_loco of `form` with its usual weights ([`ApproachWeights::of_form`]).
    pub fn of_form(form: RewardForm, yaw_error: YawError, target_speed: f32, near_distance: f32) -> Self {
        Self { form, weights: ApproachWeights::of_form(form), yaw_error, target_speed, near_distance }
    }
}

/// r_loco toward the object called `target` (0 when the scene has none).
#[derive(Debug, Clone)]
pub struct ApproachReward {
    name: String,
    target: String,
    cfg: ApproachConfig,
}

impl ApproachReward {
    /// The term logged as `name`, walking toward the object `target`.
    pub fn new(name: &str, target: &str, cfg: ApproachConfig) -> Self {
        Self { name: name.into(), target: target.into(), cfg }
    }
}

impl Reward for ApproachReward {
    fn name(&self) -> &str {
        &self.name
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let Some(object) = s.object(&self.target) else { return 0.0 };
        let to_object = (object.pose.pos - s.base.pos).xy();
        let d_xy = to_object.norm();
        let yaw_kind = match self.cfg.form {
            RewardForm::Paper => self.cfg.yaw_error,
            RewardForm::Official => YawError::Wrapped,
        };
        let w = self.cfg.weights;
        if d_xy < self.cfg.near_distance {
            return w.saturated;
        }
        let (speed, head) = walking_terms(s, &object.pose.pos, self.cfg.target_speed, yaw_kind);
        w.speed * speed + w.heading * head
    }
}

/// The two walking terms toward the world point `target`, unweighted: exp(−5(v* − d*·v_xy)²)
/// and exp(−0.75|Δθ(d*, d_b)|), with the yaw error measured as `yaw_kind` says (r_loco's, and
/// any task term that walks toward a point, e.g. carry_box's toward the goal).
pub fn walking_terms(
    s: &Snapshot,
    target: &physhsi_math::Vec3,
    target_speed: f32,
    yaw_kind: YawError,
) -> (f32, f32) {
    let to = (target - s.base.pos).xy();
    let dir = to / to.norm().max(1e-6);
    let speed = dir.dot(&s.base.lin_vel.xy());
    let err = yaw_error(yaw_kind, dir.y.atan2(dir.x), heading(&s.base.rot));
    ((-5.0 * (target_speed - speed).powi(2)).exp(), (-0.75 * err.abs()).exp())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use crate::task::{ObjectSnapshot, Pose};
    use physhsi_math::{Quat, Vec3};

    fn with_object(mut s: Snapshot, x: f32, y: f32) -> Snapshot {
        s.objects.push(ObjectSnapshot {
            name: "box".into(),
            pose: Pose::new(Vec3::new(x, y, 0.3), Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: Vec3::new(0.2, 0.2, 0.2),
            enabled: true,
        });
        s
    }

    fn cfg(form: RewardForm) -> ApproachConfig {
        ApproachConfig {
            form,
            weights: ApproachWeights::of_form(form),
            yaw_error: YawError::Wrapped,
            target_speed: 0.85,
            near_distance: 0.7,
        }
    }

    #[test]
    fn far_from_the_target_it_matches_the_paper_and_release_formulas() {
        // Robot at the origin facing +x, walking at 0.5 m/s along +x; target 3 m away at 45°.
        let mut s = with_object(resting_snapshot(), 3.0, 3.0);
        s.base.lin_vel = Vec3::new(0.5, 0.0, 0.0);
        let d = 0.5 * std::f32::consts::FRAC_1_SQRT_2;
        let yaw = std::f32::consts::FRAC_PI_4;
        let speed_term = (-5.0 * (0.85f32 - d).powi(2)).exp();
        let paper = ApproachReward::new("loco", "box", cfg(RewardForm::Paper)).compute(&s);
        assert!((paper - (speed_term + 0.5 * (-0.75 * yaw).exp())).abs() < 1e-5);
        let release = ApproachReward::new("loco", "box", cfg(RewardForm::Official)).compute(&s);
        assert!((release - (speed_term + (-0.75 * yaw).exp())).abs() < 1e-5);
    }

    #[test]
    fn it_saturates_near_the_target_and_is_zero_without_it() {
        let s = with_object(resting_snapshot(), 0.5, 0.0);
        assert_eq!(ApproachReward::new("loco", "box", cfg(RewardForm::Paper)).compute(&s), 1.5);
        assert_eq!(ApproachReward::new("loco", "box", cfg(RewardForm::Official)).compute(&s), 2.0);
        assert_eq!(ApproachReward::new("loco", "chair", cfg(RewardForm::Paper)).compute(&s), 0.0);
    }
}
