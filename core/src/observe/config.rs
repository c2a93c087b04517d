//! Settings of the policy-input builder (`[observation]`): how many proprioception frames the
//! actor's history holds and whether an episode start refills it, the critic's velocity scale
//! and the proprioception itself.
//!
//! Until 2026-12 these keys lived in `[env]`; [`crate::config::MOVED_KEYS`] still reads them
//! there (with a warning), so older config files and the configs stored beside trained policies
//! load unchanged.

use super::{PolicyInput, ProprioConfig};
use crate::profile::Profile;
use serde::{Deserialize, Serialize};

/// What the actor's and the critic's inputs are built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationConfig {
    /// Proprioception frames in the actor's history (paper 5, release 6).
    pub history_length: usize,
    /// Refill the history with the first frame at an episode start (the paper); the release
    /// keeps the previous episode's frames (spec §1.5).
    pub reset_history: bool,
    /// Scale of the pelvis linear velocity in the critic's input (2.0, spec §2.3).
    pub critic_lin_vel_scale: f32,
    /// Proprioception scales and noise.
    pub proprio: ProprioConfig,
}

impl ObservationConfig {
    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        Self {
            history_length: match profile {
                Profile::Paper => 5,
                Profile::Official => 6,
            },
            reset_history: profile == Profile::Paper,
            critic_lin_vel_scale: 2.0,
            proprio: ProprioConfig::for_profile(profile),
        }
    }

    /// Checks the ranges; the error names the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(self.history_length > 0, "observation.history_length must be at least 1 (got 0)");
        crate::config::check_positive([("observation.critic_lin_vel_scale", self.critic_lin_vel_scale)])
    }

    /// The actor's input, the task's observation in every history slot when `task_in_history`.
    pub fn actor_input(&self, task_in_history: bool) -> PolicyInput {
        PolicyInput::actor(self.history_length, self.proprio.clone(), task_in_history)
    }

    /// The critic's input.
    pub fn critic_input(&self) -> PolicyInput {
        PolicyInput::critic(self.proprio.clone(), self.critic_lin_vel_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profiles_differ_in_the_history_and_the_stale_feet() {
        let (p, o) = (
            ObservationConfig::for_profile(Profile::Paper),
            ObservationConfig::for_profile(Profile::Official),
        );
        assert_eq!((p.history_length, o.history_length), (5, 6));
        assert!(!p.proprio.stale_foot_positions && o.proprio.stale_foot_positions);
        assert!(p.reset_history && !o.reset_history);
        assert_eq!(p.critic_lin_vel_scale, o.critic_lin_vel_scale);
    }

    #[test]
    fn an_empty_history_and_a_bad_scale_are_named() {
        let mut c = ObservationConfig::for_profile(Profile::Paper);
        c.validate().unwrap();
        c.history_length = 0;
        assert!(c.validate().unwrap_err().to_string().contains("observation.history_length"));
        c.history_length = 5;
        c.critic_lin_vel_scale = f32::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("observation.critic_lin_vel_scale"));
    }

    #[test]
    fn the_inputs_follow_the_settings() {
        let c = ObservationConfig { history_length: 3, ..ObservationConfig::for_profile(Profile::Paper) };
        assert_eq!(c.actor_input(true).history_length(), 3);
        assert_eq!(c.critic_input().history_length(), 0);
    }
}
