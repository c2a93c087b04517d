//! Settings of the generic task environment (`[env]`).

use crate::observe::ProprioConfig;
use crate::profile::Profile;
use crate::task::reset::ResetConfig;
use serde::{Deserialize, Serialize};

/// How observations are stacked and environments are stepped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Number of parallel environments (the paper uses 4096 on a GPU; a 2-core CPU runs far fewer).
    pub num_envs: usize,
    /// Worker threads stepping the environments (0 = one per core). Results do not depend on it.
    pub threads: usize,
    /// Proprioception frames in the actor's history (paper 5, release 6).
    pub history_length: usize,
    /// Refill the history with the first frame at an episode start (the release keeps the
    /// previous episode's frames, spec §1.5).
    pub reset_history: bool,
    /// Frames in a discriminator window, t* + 1 (10).
    pub amp_window: usize,
    /// Scale of the pelvis linear velocity in the critic observation (2.0).
    pub critic_lin_vel_scale: f32,
    /// Proprioception scales and noise.
    pub proprio: ProprioConfig,
    /// Initial-state randomization.
    pub reset: ResetConfig,
    /// Ends an episode that follows a reference clip ([`crate::task::TaskEnv::tracked_clip`])
    /// once the pelvis is farther than this (m) from the clip's, reason
    /// `tracking_lost` (DeepMimic's early termination); 0 (the default, the paper) never does.
    /// A task without reference motions refuses any other value.
    pub reference_max_pelvis_error: f32,
}

impl EnvConfig {
    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        Self {
            num_envs: 64,
            threads: 0,
            history_length: match profile {
                Profile::Paper => 5,
                Profile::Official => 6,
            },
            reset_history: profile == Profile::Paper,
            amp_window: 10,
            critic_lin_vel_scale: 2.0,
            proprio: ProprioConfig::for_profile(profile),
            reset: ResetConfig::default(),
            reference_max_pelvis_error: 0.0,
        }
    }
}
