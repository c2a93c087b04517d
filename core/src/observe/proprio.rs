//! The 108-D proprioception o^P = [ω, g, θ, θ̇, p_ee(5×3), a_{t−1}] (paper §III-B, spec §2.1).
//!
//! Order and scales: pelvis angular velocity in the pelvis frame × 0.25 (3), projected gravity
//! (3), joint positions relative to the default pose (29), joint velocities × 0.05 (29), the five
//! end effectors (left palm, right palm, left ankle-pitch, right ankle-pitch, head) relative to
//! the pelvis in the pelvis frame (15), and the previous action (29). The release builds the two
//! foot entries from the foot positions of the previous control step (spec §2.1 "stale-foot
//! quirk"); `stale_foot_positions = true` reproduces that, the default uses current positions.

use crate::profile::Profile;
use crate::task::{NUM_JOINTS, Snapshot};
use physhsi_math::Vec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Width of one proprioception frame.
pub const PROPRIO_DIM: usize = 3 + 3 + NUM_JOINTS + NUM_JOINTS + 15 + NUM_JOINTS;

/// Uniform noise amplitudes, in the raw (pre-scale) units of the paper's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProprioNoise {
    /// Add noise to the actor's proprioception at all.
    pub enabled: bool,
    /// Angular velocity, rad/s (U(±0.3)).
    pub ang_vel: f32,
    /// Projected gravity (U(±0.05)).
    pub gravity: f32,
    /// Joint position, rad (U(±0.02)).
    pub dof_pos: f32,
    /// Joint velocity, rad/s (U(±2.0)).
    pub dof_vel: f32,
    /// End-effector positions, m (U(±0.05)).
    pub end_effectors: f32,
}

/// Scales and options of the proprioception (`[observation.proprio]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProprioConfig {
    /// Scale of the angular velocity entry (0.25).
    pub ang_vel_scale: f32,
    /// Scale of the joint velocity entry (0.05).
    pub dof_vel_scale: f32,
    /// Build the foot entries from the previous step's foot positions (release quirk).
    pub stale_foot_positions: bool,
    /// Actor observation noise.
    pub noise: ProprioNoise,
}

impl ProprioConfig {
    /// Paper defaults; `Official` also turns on the stale-foot quirk. The noise amplitudes are
    /// the same in both (the paper's table matches the release's raw amplitudes, spec §2.3).
    pub fn for_profile(profile: Profile) -> Self {
        Self {
            ang_vel_scale: 0.25,
            dof_vel_scale: 0.05,
            stale_foot_positions: profile == Profile::Official,
            noise: ProprioNoise {
                enabled: true,
                ang_vel: 0.3,
                gravity: 0.05,
                dof_pos: 0.02,
                dof_vel: 2.0,
                end_effectors: 0.05,
            },
        }
    }
}

/// The named slices of one proprioception frame, in order.
pub fn proprio_schema() -> [(&'static str, usize); 6] {
    [
        ("ang_vel", 3),
        ("projected_gravity", 3),
        ("dof_pos", NUM_JOINTS),
        ("dof_vel", NUM_JOINTS),
        ("end_effectors", 15),
        ("last_action", NUM_JOINTS),
    ]
}

/// Writes one proprioception frame of `s` into `out` (length [`PROPRIO_DIM`]). `stale_feet`
/// replaces the two foot positions (world frame) when the stale-foot quirk is on; `noise_rng`
/// adds the actor noise when given and enabled.
pub fn write_proprio(
    s: &Snapshot,
    cfg: &ProprioConfig,
    stale_feet: Option<[Vec3; 2]>,
    noise_rng: Option<&mut dyn rand::RngCore>,
    out: &mut [f32],
) {
    assert_eq!(out.len(), PROPRIO_DIM, "proprioception buffer must have {PROPRIO_DIM} values");
    let mut ee = s.links.end_effectors();
    if let (true, Some([l, r])) = (cfg.stale_foot_positions, stale_feet) {
        ee[2] = l;
        ee[3] = r;
    }
    let w = s.base.ang_vel_local() * cfg.ang_vel_scale;
    let g = s.base.projected_gravity();
    out[0..3].copy_from_slice(w.as_slice());
    out[3..6].copy_from_slice(g.as_slice());
    let mut k = 6;
    for j in 0..NUM_JOINTS {
        out[k + j] = s.q[j] - s.q_default[j];
        out[k + NUM_JOINTS + j] = s.qd[j] * cfg.dof_vel_scale;
    }
    k += 2 * NUM_JOINTS;
    for p in ee {
        out[k..k + 3].copy_from_slice(s.base.to_local(&p).as_slice());
        k += 3;
    }
    out[k..k + NUM_JOINTS].copy_from_slice(&s.action);
    if let Some(rng) = noise_rng
        && cfg.noise.enabled
    {
        add_noise(cfg, rng, out);
    }
}

fn add_noise(cfg: &ProprioConfig, rng: &mut dyn rand::RngCore, out: &mut [f32]) {
    let n = &cfg.noise;
    let amplitudes = [
        (3, n.ang_vel * cfg.ang_vel_scale),
        (3, n.gravity),
        (NUM_JOINTS, n.dof_pos),
        (NUM_JOINTS, n.dof_vel * cfg.dof_vel_scale),
        (15, n.end_effectors),
        (NUM_JOINTS, 0.0),
    ];
    let mut k = 0;
    for (len, amp) in amplitudes {
        if amp > 0.0 {
            for v in &mut out[k..k + len] {
                *v += rng.random_range(-amp..=amp);
            }
        }
        k += len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use nalgebra::{UnitQuaternion, Vector3};
    use rand::SeedableRng;

    #[test]
    fn schema_is_108_wide() {
        assert_eq!(proprio_schema().iter().map(|s| s.1).sum::<usize>(), 108);
        assert_eq!(PROPRIO_DIM, 108);
    }

    #[test]
    fn entries_follow_the_paper_order_and_scales() {
        let mut s = resting_snapshot();
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::FRAC_PI_2);
        s.base.rot = yaw;
        s.base.ang_vel = Vec3::new(0.0, 0.0, 2.0); // yaw rate: the same in the pelvis frame
        s.q[3] = 0.5;
        s.q_default[3] = 0.3;
        s.qd[4] = 10.0;
        s.prev_action = [0.7; NUM_JOINTS]; // an older action: not observed
        s.action[5] = -1.0; // the action of the step that just ended
        // Left palm 0.2 m along world +y: with the base yawed by 90° that is pelvis-frame +x.
        s.links.left_palm.pos = s.base.pos + Vec3::new(0.0, 0.2, 0.0);
        let mut out = [0.0; PROPRIO_DIM];
        write_proprio(&s, &ProprioConfig::for_profile(Profile::Paper), None, None, &mut out);
        assert!((out[2] - 0.5).abs() < 1e-6, "ω_z × 0.25");
        assert!((out[5] + 1.0).abs() < 1e-6, "g_z");
        assert!((out[6 + 3] - 0.2).abs() < 1e-6, "q − q_default");
        assert!((out[6 + 29 + 4] - 0.5).abs() < 1e-6, "q̇ × 0.05");
        let ee = 6 + 58;
        assert!((out[ee] - 0.2).abs() < 1e-6 && out[ee + 1].abs() < 1e-6, "palm in pelvis frame");
        let act = ee + 15;
        assert_eq!(out[act + 5], -1.0, "the action just applied is observed as the last action");
        assert_eq!(out[act], 0.0);
    }

    #[test]
    fn stale_feet_are_used_only_when_the_quirk_is_on() {
        let s = resting_snapshot();
        let stale = [s.base.pos + Vec3::new(0.5, 0.0, -0.7), s.base.pos + Vec3::new(0.5, 0.0, -0.7)];
        let foot_x = 6 + 58 + 6;
        let mut out = [0.0; PROPRIO_DIM];
        write_proprio(&s, &ProprioConfig::for_profile(Profile::Paper), Some(stale), None, &mut out);
        assert!(out[foot_x].abs() < 1e-6);
        write_proprio(&s, &ProprioConfig::for_profile(Profile::Official), Some(stale), None, &mut out);
        assert!((out[foot_x] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn noise_stays_within_its_amplitudes_and_leaves_actions_clean() {
        let s = resting_snapshot();
        let cfg = ProprioConfig::for_profile(Profile::Paper);
        let mut clean = [0.0; PROPRIO_DIM];
        write_proprio(&s, &cfg, None, None, &mut clean);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut max_dev = [0.0f32; PROPRIO_DIM];
        for _ in 0..200 {
            let mut noisy = [0.0; PROPRIO_DIM];
            write_proprio(&s, &cfg, None, Some(&mut rng), &mut noisy);
            for i in 0..PROPRIO_DIM {
                max_dev[i] = max_dev[i].max((noisy[i] - clean[i]).abs());
            }
        }
        assert!(max_dev[0] <= 0.075 + 1e-6 && max_dev[0] > 0.05, "ω noise {}", max_dev[0]);
        assert!(max_dev[6 + 29] <= 0.1 + 1e-6 && max_dev[6 + 29] > 0.07, "q̇ noise");
        assert!(max_dev[6 + 58 + 15..].iter().all(|&d| d == 0.0), "actions are noise-free");
    }
}
