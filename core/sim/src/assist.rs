//! A training aid that is not part of the robot: an upright spring on the pelvis, the "helping
//! hand" of assisted-learning curricula (e.g. HoST's pulling force for standing up). It pulls the
//! pelvis's up axis toward the world's and damps its roll and pitch rates, so a policy can explore
//! stepping and sitting before it can balance; a curriculum lowers it to nothing during training
//! (`physhsi_core::env::AssistConfig`). Evaluation and deployment never apply it.

use physhsi_math::{Quat, Vec3};

/// Gains of the upright spring; both 0 (the default) apply nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UprightAssist {
    /// Torque per radian of pelvis tilt (N·m/rad).
    pub stiffness: f32,
    /// Torque per rad/s of the pelvis's roll and pitch rate (N·m·s/rad; yaw is not damped). It is explicit and acts on the pelvis
    /// alone: at the release's 5 ms substep 10 is stable on the G1 and 20 is not.
    pub damping: f32,
}

impl UprightAssist {
    /// No assistance.
    pub const OFF: UprightAssist = UprightAssist { stiffness: 0.0, damping: 0.0 };

    /// Whether it applies any torque.
    pub fn is_active(&self) -> bool {
        self.stiffness != 0.0 || self.damping != 0.0
    }

    /// Both gains multiplied by `scale` (a curriculum's current strength).
    pub fn scaled(&self, scale: f32) -> UprightAssist {
        UprightAssist { stiffness: self.stiffness * scale, damping: self.damping * scale }
    }

    /// The world-frame torque on a pelvis at orientation `rot` (pelvis to world) turning at
    /// `ang_vel` (world frame): `k·θ·n̂ − d·(ω − (ω·ẑ)ẑ)`, where θ is the angle between the
    /// pelvis's up axis `u` and the world's `ẑ` and `n̂ = (u × ẑ)/|u × ẑ|` the axis that turns
    /// `u` back up. Upside down (u = −ẑ) the axis is undefined and only the damping acts.
    pub fn torque(&self, rot: &Quat, ang_vel: &Vec3) -> Vec3 {
        let up = rot * Vec3::z();
        let z = Vec3::z();
        let axis = up.cross(&z);
        let sin = axis.norm();
        let angle = sin.atan2(up.dot(&z));
        let spring = if sin > 1e-6 { axis * (self.stiffness * angle / sin) } else { Vec3::zeros() };
        let tilt_rate = ang_vel - z * ang_vel.dot(&z);
        spring - tilt_rate * self.damping
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASSIST: UprightAssist = UprightAssist { stiffness: 300.0, damping: 40.0 };

    #[test]
    fn upright_and_still_gets_no_torque() {
        let yawed = Quat::from_euler_angles(0.0, 0.0, 1.3);
        assert_eq!(ASSIST.torque(&yawed, &Vec3::new(0.0, 0.0, 2.0)), Vec3::zeros());
    }

    #[test]
    fn a_pitched_pelvis_is_pulled_back_by_stiffness_times_angle() {
        // Pitched forward by 0.3 rad about +y: the up axis leans toward +x; the restoring
        // torque is about −y with magnitude 300 · 0.3 = 90 N·m.
        let pitched = Quat::from_euler_angles(0.0, 0.3, 0.0);
        let t = ASSIST.torque(&pitched, &Vec3::zeros());
        assert!((t - Vec3::new(0.0, -90.0, 0.0)).norm() < 1e-3, "{t:?}");
        // Rolled by −0.2 rad about +x: the torque is about +x, 60 N·m.
        let rolled = Quat::from_euler_angles(-0.2, 0.0, 0.0);
        let t = ASSIST.torque(&rolled, &Vec3::zeros());
        assert!((t - Vec3::new(60.0, 0.0, 0.0)).norm() < 1e-3, "{t:?}");
    }

    #[test]
    fn damping_acts_on_roll_and_pitch_rates_only() {
        let t = ASSIST.torque(&Quat::identity(), &Vec3::new(0.5, -1.0, 3.0));
        assert!((t - Vec3::new(-20.0, 40.0, 0.0)).norm() < 1e-4, "{t:?}");
    }

    #[test]
    fn upside_down_only_damps_and_scaling_scales_both_gains() {
        let flipped = Quat::from_euler_angles(std::f32::consts::PI, 0.0, 0.0);
        let t = ASSIST.torque(&flipped, &Vec3::new(1.0, 0.0, 0.0));
        assert!(t.iter().all(|v| v.is_finite()));
        assert!((t - Vec3::new(-40.0, 0.0, 0.0)).norm() < 1e-2, "{t:?}");
        let half = ASSIST.scaled(0.5);
        assert_eq!((half.stiffness, half.damping), (150.0, 20.0));
        assert!(!ASSIST.scaled(0.0).is_active() && ASSIST.is_active() && !UprightAssist::OFF.is_active());
    }
}
