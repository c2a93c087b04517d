//! Settings of the generic task environment (`[env]`).

use crate::profile::Profile;
use crate::task::reset::ResetConfig;
use serde::{Deserialize, Serialize};

/// How environments are stepped and reset (the policy inputs: [`crate::observe::ObservationConfig`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Number of parallel environments (the paper uses 4096 on a GPU; a 2-core CPU runs far fewer).
    pub num_envs: usize,
    /// Worker threads stepping the environments (0 = one per core). Results do not depend on it.
    pub threads: usize,
    /// Frames in a discriminator window, t* + 1 (10).
    pub amp_window: usize,
    /// Initial-state randomization.
    pub reset: ResetConfig,
    /// Ends an episode that follows a reference clip ([`crate::task::TaskEnv::tracked_clip`])
    /// once the pelvis is farther than this (m) from the clip's, reason
    /// `tracking_lost` (DeepMimic's early termination); 0 (the default, the paper) never does.
    /// A task without reference motions refuses any other value.
    pub reference_max_pelvis_error: f32,
}

impl EnvConfig {
    /// Defaults of `profile` (the same in both: what differs between the paper and the
    /// release here is the policy inputs').
    pub fn for_profile(_profile: Profile) -> Self {
        Self {
            num_envs: 64,
            threads: 0,
            amp_window: 10,
            reset: ResetConfig::default(),
            reference_max_pelvis_error: 0.0,
        }
    }
}
