//! Integration tests live in tests/tests; the crate's binary `physhsi-fixture` is the third-party
//! CLI they drive. This library holds what several of those tests build the same way.

use physhsi_assets::Assets;
use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::env::TaskVecEnv;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_sit_down::SitDown;

/// Envs of [`still_sit_down_env`].
pub const STILL_ENVS: usize = 8;

/// A paper-profile sit_down env with `sets` `--set` overrides (`key=value`).
pub fn sit_down_env(assets: &Assets, sets: &[&str]) -> TaskVecEnv {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).expect("a key=value override")).collect();
    let mut settings = RunSettings::build(&SitDown, Profile::Paper, None, &sets).expect("sit_down settings");
    build_task(&SitDown, &mut settings, assets).expect("the sit_down env").env
}

/// A [`sit_down_env`] of [`STILL_ENVS`] envs on one thread whose episodes start at rest and
/// without joint noise (reference and default starts alike), with `extra` overrides on top.
pub fn still_sit_down_env(assets: &Assets, extra: &[&str]) -> TaskVecEnv {
    let still = [
        "env.num_envs=8",
        "env.threads=1",
        "env.reset.default_root_velocity=0.0",
        "env.reset.reference_root_velocity=0.0",
        "env.reset.joint_noise=0.0",
    ];
    sit_down_env(assets, &[&still[..], extra].concat())
}
