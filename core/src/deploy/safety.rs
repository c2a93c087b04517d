//! The safety triggers: what makes the runtime switch to damping, checked on every tick.

use super::config::SafetyConfig;
use super::robot::RobotReading;
use crate::task::JointVec;
use physhsi_assets::joints::G1_JOINT_NAMES;
use physhsi_math::projected_gravity;
use serde::Serialize;
use std::time::Duration;

/// Why the runtime stopped the policy.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "trigger", rename_all = "snake_case")]
pub enum Trigger {
    /// No state has arrived for longer than `deploy.safety.max_state_age_ms`.
    StaleState {
        /// Age of the newest state (ms).
        age_ms: f32,
    },
    /// A state, observation or action value is NaN or infinite.
    NonFinite {
        /// Which one (`state`, `observation`, `action`).
        what: &'static str,
    },
    /// A joint is past its position limit by more than the margin.
    JointPosition {
        /// The joint's name.
        joint: &'static str,
        /// Its position (rad).
        q: f32,
        /// The limit it passed (rad).
        limit: f32,
    },
    /// A joint moves faster than allowed.
    JointVelocity {
        /// The joint's name.
        joint: &'static str,
        /// Its speed (rad/s).
        qd: f32,
        /// The allowed speed (rad/s).
        limit: f32,
    },
    /// The pelvis is tilted past `deploy.safety.max_tilt_rad`.
    Tilt {
        /// Angle between the pelvis z axis and the vertical (rad).
        angle: f32,
    },
    /// The task observes objects and no localization arrived for too long.
    PerceptionLost {
        /// Age of the newest localization (s); infinite when none ever arrived.
        age_s: f32,
    },
    /// The operator stopped (Ctrl-C, a key, the remote's stop button).
    OperatorStop,
    /// The control loop stopped ticking and the watchdog damped the motors.
    Watchdog,
}

impl Trigger {
    /// A short name for logs and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Trigger::StaleState { .. } => "stale_state",
            Trigger::NonFinite { .. } => "non_finite",
            Trigger::JointPosition { .. } => "joint_position",
            Trigger::JointVelocity { .. } => "joint_velocity",
            Trigger::Tilt { .. } => "tilt",
            Trigger::PerceptionLost { .. } => "perception_lost",
            Trigger::OperatorStop => "operator_stop",
            Trigger::Watchdog => "watchdog",
        }
    }
}

/// The limits the state is checked against.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyLimits {
    /// The configured thresholds.
    pub cfg: SafetyConfig,
    /// Lowest position per joint (URDF, rad).
    pub lower: JointVec,
    /// Highest position per joint.
    pub upper: JointVec,
    /// Velocity limit per joint (URDF, rad/s).
    pub velocity: JointVec,
}

impl SafetyLimits {
    /// The first trigger a state fires at time `now`, if any (stale state, non-finite values,
    /// joint position and velocity, tilt, in that order).
    pub fn check_state(&self, r: Option<&RobotReading>, now: Duration) -> Option<Trigger> {
        let Some(r) = r else {
            return Some(Trigger::StaleState { age_ms: f32::INFINITY });
        };
        let age_ms = now.saturating_sub(r.received).as_secs_f32() * 1e3;
        if age_ms > self.cfg.max_state_age_ms {
            return Some(Trigger::StaleState { age_ms });
        }
        let finite = r.q.iter().chain(&r.qd).chain(r.gyro.iter()).all(|v| v.is_finite())
            && r.imu_rot.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Some(Trigger::NonFinite { what: "state" });
        }
        let margin = self.cfg.joint_limit_margin_rad;
        for (j, joint) in G1_JOINT_NAMES.iter().enumerate() {
            let q = r.q[j];
            if q < self.lower[j] - margin || q > self.upper[j] + margin {
                let limit = if q < self.lower[j] { self.lower[j] } else { self.upper[j] };
                return Some(Trigger::JointPosition { joint, q, limit });
            }
            let limit = self.velocity[j] * self.cfg.joint_velocity_factor;
            if r.qd[j].abs() > limit {
                return Some(Trigger::JointVelocity { joint, qd: r.qd[j], limit });
            }
        }
        let g = projected_gravity(&r.imu_rot);
        let angle = (-g.z).clamp(-1.0, 1.0).acos();
        (angle > self.cfg.max_tilt_rad).then_some(Trigger::Tilt { angle })
    }

    /// `PerceptionLost` when the newest localization (received at `received`) is older than
    /// the timeout at `now`.
    pub fn check_localization(&self, received: Option<Duration>, now: Duration) -> Option<Trigger> {
        let age_s = received.map_or(f32::INFINITY, |t| now.saturating_sub(t).as_secs_f32());
        (age_s > self.cfg.perception_timeout_s).then_some(Trigger::PerceptionLost { age_s })
    }
}

/// `NonFinite { what }` when any value is NaN or infinite.
pub fn check_finite(values: &[f32], what: &'static str) -> Option<Trigger> {
    values.iter().any(|v| !v.is_finite()).then_some(Trigger::NonFinite { what })
}
