//! A training aid that is not part of the robot: an upright spring on the pelvis, the "helping
//! hand" of assisted-learning curricula (e.g. HoST's pulling force for standing up). It pulls the
//! pelvis's up axis toward the world's and damps its roll and pitch rates, so a policy can explore
//! stepping and sitting before it can balance; a curriculum lowers it to nothing during training
//! (`physhsi_core::env::AssistConfig`). Evaluation and deployment never apply it.
//!
//! Also a measurement aid, the [`PelvisHarness`]: a spring-damper that carries the pelvis along
//! a given pose trajectory (a clip's), so that open-loop replays of walking keep walking and
//! what the feet do on the ground can be measured (`physhsi data contact-fidelity`).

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

/// A 6-DoF spring-damper from the pelvis to a moving target pose (world frame). The caller
/// moves the target every control step; the world applies the wrench at the pelvis's centre of
/// mass on every substep. Explicit and on the pelvis alone, like [`UprightAssist`]: keep the
/// damping small (at the 5 ms substep about 200 N·s/m and 10 N·m·s/rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PelvisHarness {
    /// Target pelvis position (m).
    pub pos: Vec3,
    /// Target pelvis orientation.
    pub rot: Quat,
    /// Target linear velocity of the pelvis origin (m/s).
    pub lin_vel: Vec3,
    /// Target angular velocity (rad/s).
    pub ang_vel: Vec3,
    /// Force per metre of position error (N/m).
    pub stiffness: f32,
    /// Force per m/s of velocity error (N·s/m).
    pub damping: f32,
    /// Torque per radian of orientation error (N·m/rad).
    pub angular_stiffness: f32,
    /// Torque per rad/s of angular velocity error (N·m·s/rad).
    pub angular_damping: f32,
}

impl PelvisHarness {
    /// The world-frame force and torque on a pelvis at `pos`, `rot` moving at `lin_vel`,
    /// `ang_vel`: `k·(p* − p) + d·(v* − v)` and `k_r·e + d_r·(ω* − ω)`, where `e` is the rotation
    /// vector of `rot* · rot⁻¹` (the turn that brings the pelvis to its target).
    pub fn wrench(&self, pos: &Vec3, rot: &Quat, lin_vel: &Vec3, ang_vel: &Vec3) -> (Vec3, Vec3) {
        let force = (self.pos - pos) * self.stiffness + (self.lin_vel - lin_vel) * self.damping;
        let turn = (self.rot * rot.inverse()).scaled_axis();
        let torque = turn * self.angular_stiffness + (self.ang_vel - ang_vel) * self.angular_damping;
        (force, torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_harness_pulls_toward_its_target_pose_and_velocity() {
        let h = PelvisHarness {
            pos: Vec3::new(1.0, 0.0, 0.8),
            rot: Quat::from_euler_angles(0.0, 0.0, 0.5),
            lin_vel: Vec3::new(0.5, 0.0, 0.0),
            ang_vel: Vec3::zeros(),
            stiffness: 1000.0,
            damping: 100.0,
            angular_stiffness: 200.0,
            angular_damping: 10.0,
        };
        // 0.1 m short along x and 0.2 m/s slow: 100 + 20 N along x; yawed 0.3 rad short:
        // 60 N·m about +z; spinning about x at 1 rad/s: −10 N·m about x.
        let (f, t) = h.wrench(
            &Vec3::new(0.9, 0.0, 0.8),
            &Quat::from_euler_angles(0.0, 0.0, 0.2),
            &Vec3::new(0.3, 0.0, 0.0),
            &Vec3::new(1.0, 0.0, 0.0),
        );
        assert!((f - Vec3::new(120.0, 0.0, 0.0)).norm() < 1e-3, "{f:?}");
        assert!((t - Vec3::new(-10.0, 0.0, 60.0)).norm() < 1e-3, "{t:?}");
        let (f, t) = h.wrench(&h.pos, &h.rot, &h.lin_vel, &h.ang_vel);
        assert!(f.norm() < 1e-4 && t.norm() < 1e-4, "{f:?} {t:?}");
    }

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
