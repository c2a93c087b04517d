//! The release's actuator: explicit PD torques recomputed every substep, and the action-delay ring
//! buffer (spec §1.2).
//!
//! τ = clip([kp·Kp_f·(q_default + a_delayed − q) − kd·Kd_f·q̇]·strength + offset, ±effort), where
//! `a_delayed` is an already-scaled action (0.25·a) taken from the delay buffer.

use crate::model::{JointArray, NUM_JOINTS};
use crate::randomization::EpisodeParams;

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
    /// Writes the clipped torques for a scaled, delayed action into `tau` and the same torques
    /// before clipping into `tau_raw` (the torque-limit penalty reads them).
    pub fn torques(
        &self,
        params: &EpisodeParams,
        scaled_action: &JointArray,
        q: &JointArray,
        qd: &JointArray,
        tau: &mut JointArray,
        tau_raw: &mut JointArray,
    ) {
        for i in 0..NUM_JOINTS {
            let target = self.q_default[i] + scaled_action[i];
            let pd =
                self.kp[i] * params.kp_factor[i] * (target - q[i]) - self.kd[i] * params.kd_factor[i] * qd[i];
            let raw = pd * params.motor_strength[i] + params.actuation_offset[i];
            tau_raw[i] = raw;
            tau[i] = raw.clamp(-self.effort[i], self.effort[i]);
        }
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
        let q = [0.12; NUM_JOINTS];
        let mut qd = [0.0; NUM_JOINTS];
        qd[0] = 0.3;
        let mut tau = [0.0; NUM_JOINTS];
        let mut raw = [0.0; NUM_JOINTS];
        g.torques(&p, &a, &q, &qd, &mut tau, &mut raw);
        assert!(raw[1] > 25.0, "the raw torque is kept before clipping: {}", raw[1]);
        // [100·1.1·(0.1 + 0.05 − 0.12) − 2·0.9·0.3]·0.95 + 0.5 = (3.3 − 0.54)·0.95 + 0.5
        assert!((tau[0] - ((3.3 - 0.54) * 0.95 + 0.5)).abs() < 1e-5, "{}", tau[0]);
        // 100·(0.1 + 1 − 0.12) = 98 → clipped to the 25 N·m effort
        assert_eq!(tau[1], 25.0);
        // zero action: 100·(0.1 − 0.12) = −2
        assert!((tau[2] + 2.0).abs() < 1e-5);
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
