//! Blow-up detection: a world whose state became unphysical is reported, never a panic.

use crate::config::BlowUpThresholds;
use crate::model::NUM_JOINTS;
use physhsi_math::Vec3;

/// Why a world was declared blown up.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum BlowUp {
    /// A coordinate or velocity became NaN or infinite (or rapier quarantined a body).
    NonFinite,
    /// A joint moved faster than the threshold.
    JointVelocity {
        /// Joint index (`joint_id.txt` order).
        joint: usize,
        /// Its velocity (rad/s).
        value: f32,
    },
    /// The pelvis moved or spun faster than the thresholds.
    RootVelocity {
        /// Linear speed (m/s).
        linear: f32,
        /// Angular speed (rad/s).
        angular: f32,
    },
    /// The pelvis is far below the ground.
    BelowGround {
        /// Pelvis height (m).
        z: f32,
    },
    /// A contact penetrates deeper than the threshold.
    DeepPenetration {
        /// Penetration depth (m).
        depth: f32,
    },
    /// rapier panicked inside its step; the world was rebuilt.
    EnginePanic,
}

impl BlowUp {
    /// Short stable name, used as a statistics key.
    pub fn name(&self) -> &'static str {
        match self {
            BlowUp::NonFinite => "non_finite",
            BlowUp::JointVelocity { .. } => "joint_velocity",
            BlowUp::RootVelocity { .. } => "root_velocity",
            BlowUp::BelowGround { .. } => "below_ground",
            BlowUp::DeepPenetration { .. } => "deep_penetration",
            BlowUp::EnginePanic => "engine_panic",
        }
    }
}

/// Outcome of one control step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum StepHealth {
    /// The world stepped normally.
    Ok,
    /// The world blew up; it stopped stepping and must be reset.
    BlownUp(BlowUp),
}

impl StepHealth {
    /// `true` for [`StepHealth::Ok`].
    pub fn is_ok(&self) -> bool {
        matches!(self, StepHealth::Ok)
    }
}

/// Checks joint and root state against the thresholds (cheap: done before every substep).
pub(crate) fn check_state(
    t: &BlowUpThresholds,
    q: &[f32; NUM_JOINTS],
    qd: &[f32; NUM_JOINTS],
    root_pos: Vec3,
    root_linvel: Vec3,
    root_angvel: Vec3,
) -> Option<BlowUp> {
    let finite = q.iter().chain(qd.iter()).all(|v| v.is_finite())
        && root_pos.iter().chain(root_linvel.iter()).chain(root_angvel.iter()).all(|v| v.is_finite());
    if !finite {
        return Some(BlowUp::NonFinite);
    }
    if let Some((joint, &value)) = qd.iter().enumerate().find(|(_, v)| v.abs() > t.max_joint_velocity) {
        return Some(BlowUp::JointVelocity { joint, value });
    }
    let (linear, angular) = (root_linvel.norm(), root_angvel.norm());
    if linear > t.max_root_linear_velocity || angular > t.max_root_angular_velocity {
        return Some(BlowUp::RootVelocity { linear, angular });
    }
    if root_pos.z < t.min_pelvis_height {
        return Some(BlowUp::BelowGround { z: root_pos.z });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_threshold_trips_its_own_reason() {
        let t = BlowUpThresholds::default();
        let z = [0.0; NUM_JOINTS];
        let up = Vec3::new(0.0, 0.0, 0.8);
        let o = Vec3::zeros();
        assert_eq!(check_state(&t, &z, &z, up, o, o), None);
        let mut qd = z;
        qd[7] = -150.0;
        assert_eq!(
            check_state(&t, &z, &qd, up, o, o),
            Some(BlowUp::JointVelocity { joint: 7, value: -150.0 })
        );
        let mut q = z;
        q[3] = f32::NAN;
        assert_eq!(check_state(&t, &q, &z, up, o, o), Some(BlowUp::NonFinite));
        assert!(matches!(
            check_state(&t, &z, &z, up, Vec3::new(80.0, 0.0, 0.0), o),
            Some(BlowUp::RootVelocity { .. })
        ));
        assert_eq!(
            check_state(&t, &z, &z, Vec3::new(0.0, 0.0, -1.0), o, o),
            Some(BlowUp::BelowGround { z: -1.0 })
        );
    }
}
