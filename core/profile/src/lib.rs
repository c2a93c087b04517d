//! The two recipes the framework reproduces: the paper's values and the released code's values.
//!
//! Every place where the paper and the release disagree is a config key whose default comes from
//! the paper; `profile = "official"` switches every such key to the released value at once
//! (`official_implementation.md` §13). The profile is chosen first, then a config file and
//! `--set` overrides change single keys on top of it.

pub mod layering;
pub mod optional;

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which recipe supplies the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// The values printed in the PhysHSI paper (the default).
    #[default]
    Paper,
    /// The values of the released training code.
    Official,
}

impl Profile {
    /// Both profiles, paper first.
    pub const ALL: [Profile; 2] = [Profile::Paper, Profile::Official];

    /// The lowercase name used in config files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Official => "official",
        }
    }
}

impl fmt::Display for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A profile name that is neither `paper` nor `official`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown profile `{0}`: expected `paper` or `official`")]
pub struct UnknownProfile(pub String);

impl FromStr for Profile {
    type Err = UnknownProfile;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(Profile::Paper),
            "official" => Ok(Profile::Official),
            other => Err(UnknownProfile(other.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_rejected() {
        for p in Profile::ALL {
            assert_eq!(p.as_str().parse::<Profile>().unwrap(), p);
        }
        let err = "offical".parse::<Profile>().unwrap_err().to_string();
        assert!(err.contains("offical") && err.contains("official"), "{err}");
        assert_eq!(Profile::default(), Profile::Paper);
    }
}
