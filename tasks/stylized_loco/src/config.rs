//! The stylized_loco task's configuration (`[task]`), with the paper's values by default and
//! the release's under `profile = "official"`.

use crate::command::CommandConfig;
use crate::rewards::TrackingRewardConfig;
use crate::terrain::TerrainConfig;
use physhsi_core::Profile;
use physhsi_core::task::kit::termination::UprightLimits;
use serde::{Deserialize, Serialize};

/// All stylized_loco settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StylizedLocoConfig {
    /// The built-in style to walk in (`dinosaur`, `highknee`), when `style_dir` is empty.
    pub style: String,
    /// A folder with a `style.toml` (and its clips): a style of your own. Empty: the
    /// built-in `style`.
    pub style_dir: String,
    /// Episode time limit (release 15 s).
    pub episode_length_s: f32,
    /// Probability of a reference-state start from the style's clips (release 0.5).
    pub reference_probability: f32,
    /// How commands are drawn.
    pub command: CommandConfig,
    /// The tracking terms.
    pub rewards: TrackingRewardConfig,
    /// When an episode ends early: the release's tilt band and a pelvis below 0.35 m (spec
    /// §1.4, styleloco).
    pub termination: UprightLimits,
    /// The ground: the release's rough terrain in both profiles (the paper names none).
    pub terrain: TerrainConfig,
}

impl StylizedLocoConfig {
    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        Self {
            style: "dinosaur".into(),
            style_dir: String::new(),
            episode_length_s: 15.0,
            reference_probability: 0.5,
            command: CommandConfig::default(),
            rewards: match profile {
                Profile::Paper => TrackingRewardConfig::paper(),
                Profile::Official => TrackingRewardConfig::official(),
            },
            termination: UprightLimits::release(0.35),
            terrain: TerrainConfig::default(),
        }
    }

    /// Checks every value; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        physhsi_core::config::check_positive([("task.episode_length_s", self.episode_length_s)])?;
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.reference_probability),
            "task.reference_probability = {}: expected a probability in [0, 1]",
            self.reference_probability
        );
        self.command.validate()?;
        self.terrain.validate()?;
        self.rewards.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profiles_differ_in_the_reward_weights() {
        let (p, o) = (
            StylizedLocoConfig::for_profile(Profile::Paper),
            StylizedLocoConfig::for_profile(Profile::Official),
        );
        assert_eq!((p.rewards.lin_weight, o.rewards.lin_weight), (1.0, 3.0));
        assert_eq!(p.termination, o.termination);
        assert_eq!(p.termination.min_pelvis_height, 0.35);
        p.validate().unwrap();
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = StylizedLocoConfig::for_profile(Profile::Paper);
        c.reference_probability = 1.5;
        assert!(c.validate().unwrap_err().to_string().contains("task.reference_probability = 1.5"));
        let mut c = StylizedLocoConfig::for_profile(Profile::Paper);
        c.command.resample_s = 0.0;
        assert!(c.validate().unwrap_err().to_string().contains("task.command.resample_s"));
    }
}
