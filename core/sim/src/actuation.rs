//! The release's actuator: the PD law of every joint for one physics substep, and the
//! action-delay ring buffer (spec §1.2).
//!
//! τ = clip([kp·Kp_f·(q_default + a_delayed − q) − kd·Kd_f·q̇]·strength + offset, ±effort), where
//! `a_delayed` is an already-scaled action (0.25·a) taken from the delay buffer. The law is
//! written as one [`JointDrive`] per joint, which the world either evaluates at the start of the
//! substep (the release's explicit law) or hands to rapier's implicit joint springs
//! ([`crate::config::PdIntegration`]).

use crate::model::{JointArray, NUM_JOINTS};
use crate::randomization::EpisodeParams;

/// One joint's PD law for a substep:
/// τ = gain·[kp·(target − q) + kd·(target_velocity − q̇)] + feedforward, clipped to ±effort.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct JointDrive {
    /// Position gain (N·m/rad) before `gain`.
    pub kp: f32,
    /// Velocity gain (N·m·s/rad) before `gain`.
    pub kd: f32,
    /// Factor on the PD part (the episode's motor strength; 1 for a robot command).
    pub gain: f32,
    /// Position target q* (rad).
    pub target: f32,
    /// Velocity target q̇* (rad/s).
    pub target_velocity: f32,
    /// Torque added after the PD part (the episode's actuation offset, or a command's τ_ff).
    pub feedforward: f32,
}

impl JointDrive {
    /// The law's torque at `(q, q̇)`, before clipping.
    pub fn torque(&self, q: f32, qd: f32) -> f32 {
        (self.kp * (self.target - q) + self.kd * (self.target_velocity - qd)) * self.gain + self.feedforward
    }

    /// The stiffness (N·m/rad) and damping (N·m·s/rad) the law puts on the joint.
    pub fn stiffness_damping(&self) -> (f32, f32) {
        (self.kp * self.gain, self.kd * self.gain)
    }

    /// The part of the law that does not depend on the state: gain·kd·q̇* + feedforward.
    pub fn state_free_torque(&self) -> f32 {
        self.kd * self.target_velocity * self.gain + self.feedforward
    }
}

/// Constant per-joint terms of the PD law.
#[derive(Debug, Clone)]
pub(crate) struct PdGains {
    /// kp per joint.
    pub kp: JointArray,
    /// kd per joint.
    pub kd: JointArray,
    /// Effort limit per joint.
    pub effort: JointArray,
    /// q_default per joint.
    pub q_default: JointArray,
}

impl PdGains {
    /// The drive of every joint for a scaled, delayed action under the episode's parameters.
    pub fn drives(&self, params: &EpisodeParams, scaled_action: &JointArray) -> [JointDrive; NUM_JOINTS] {
        std::array::from_fn(|i| JointDrive {
            kp: self.kp[i] * params.kp_factor[i],
            kd: self.kd[i] * params.kd_factor[i],
            gain: params.motor_strength[i],
            target: self.q_default[i] + scaled_action[i],
            target_velocity: 0.0,
            feedforward: params.actuation_offset[i],
        })
    }
}

/// Ring buffer of scaled actions, pushed every physics substep; entry `len − 1 − d` is the
/// action delayed by `d` substeps.
#[derive(Debug, Clone)]
pub(crate) struct DelayBuffer {
    slots: Vec<JointArray>,
    newest: usize,
}

impl DelayBuffer {
    /// A buffer of `len ≥ 1` slots, all holding `fill`.
    pub fn new(len: usize, fill: JointArray) -> Self {
        Self { slots: vec![fill; len.max(1)], newest: 0 }
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Sets every slot to `fill` (at reset: q − q_default, so the target holds the pose).
    pub fn fill(&mut self, fill: JointArray) {
        self.slots.iter_mut().for_each(|s| *s = fill);
    }

    /// Pushes the newest action, dropping the oldest.
    pub fn push(&mut self, action: JointArray) {
        self.newest = (self.newest + 1) % self.slots.len();
        self.slots[self.newest] = action;
    }

    /// The action pushed `delay` pushes ago (`delay` < len, checked by the caller).
    pub fn delayed(&self, delay: usize) -> &JointArray {
        let n = self.slots.len();
        &self.slots[(self.newest + n - delay % n) % n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PdGains {
        PdGains {
            kp: [100.0; NUM_JOINTS],
            kd: [2.0; NUM_JOINTS],
            effort: [25.0; NUM_JOINTS],
            q_default: [0.1; NUM_JOINTS],
        }
    }

    #[test]
    fn pd_law_matches_hand_computed_values() {
        let g = gains();
        let mut p = EpisodeParams::default();
        p.kp_factor[0] = 1.1;
        p.kd_factor[0] = 0.9;
        p.motor_strength[0] = 0.95;
        p.actuation_offset[0] = 0.5;
        let mut a = [0.0; NUM_JOINTS];
        a[0] = 0.05; // already scaled
        a[1] = 1.0; // saturates
        let d = g.drives(&p, &a);
        // [100·1.1·(0.1 + 0.05 − 0.12) − 2·0.9·0.3]·0.95 + 0.5 = (3.3 − 0.54)·0.95 + 0.5
        assert!((d[0].torque(0.12, 0.3) - ((3.3 - 0.54) * 0.95 + 0.5)).abs() < 1e-5);
        // 100·(0.1 + 1 − 0.12) = 98, beyond the 25 N·m effort (the world clips it)
        assert!((d[1].torque(0.12, 0.0) - 98.0).abs() < 1e-4);
        // zero action: 100·(0.1 − 0.12) = −2
        assert!((d[2].torque(0.12, 0.0) + 2.0).abs() < 1e-5);
        // The implicit split: stiffness and damping scaled by the strength, the offset apart.
        let (k, c) = d[0].stiffness_damping();
        assert!((k - 104.5).abs() < 1e-4 && (c - 1.71).abs() < 1e-5, "{k} {c}");
        assert_eq!(d[0].state_free_torque(), 0.5);
        let law = k * (d[0].target - 0.12) - c * 0.3 + d[0].state_free_torque();
        assert!((law - d[0].torque(0.12, 0.3)).abs() < 1e-5);
    }

    #[test]
    fn a_velocity_target_enters_through_the_damping_and_the_state_free_torque() {
        let d =
            JointDrive { kp: 40.0, kd: 2.0, gain: 1.0, target: 0.3, target_velocity: 1.5, feedforward: -0.7 };
        // 40·(0.3 − 0.1) + 2·(1.5 − 0.5) − 0.7 = 8 + 2 − 0.7
        assert!((d.torque(0.1, 0.5) - 9.3).abs() < 1e-5);
        assert!((d.state_free_torque() - (3.0 - 0.7)).abs() < 1e-6);
    }

    #[test]
    fn delay_buffer_returns_the_action_pushed_d_substeps_ago() {
        let mut b = DelayBuffer::new(5, [-1.0; NUM_JOINTS]);
        for k in 0..3 {
            b.push([k as f32; NUM_JOINTS]);
        }
        assert_eq!(b.delayed(0)[0], 2.0);
        assert_eq!(b.delayed(2)[0], 0.0);
        assert_eq!(b.delayed(4)[0], -1.0, "older slots still hold the reset fill");
        b.fill([7.0; NUM_JOINTS]);
        assert_eq!(b.delayed(3)[0], 7.0);
        assert_eq!(b.len(), 5);
    }
}
