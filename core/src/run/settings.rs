//! The effective settings of a run: every section's profile defaults, a config file and `--set`
//! overrides layered into one TOML table, then split into the owners' structs.
//!
//! Sections: `profile`, `sim` (simulator), `randomization` (domain randomization), `env`
//! (observations, resets, env count), `rewards.regularization`, `rewards.tracking` (the optional
//! reference-tracking shaping term), `learn` (PPO, AMP, networks,
//! reward composition, seed, iterations) and `task` (the task's own keys).

use crate::config::{self, ConfigError};
use crate::deploy::DeployConfig;
use crate::env::EnvConfig;
use crate::observe::ObservationConfig;
use crate::profile::Profile;
use crate::rewards::{RegularizationConfig, TrackingConfig};
use crate::task::Task;
use physhsi_learn::config::LearnConfig;
use physhsi_sim::{DomainRandomization, SimConfig};
use std::path::Path;
use toml::{Table, Value};

/// Where a run's configuration comes from on the command line: a profile, a file laid over
/// it, `--set` overrides laid over both.
#[derive(Debug, Clone, clap::Args)]
pub struct ConfigLayers {
    /// Profile the defaults come from (a config file's `profile` key and `--set profile=` win).
    #[arg(long, value_enum, default_value_t = Profile::Paper)]
    pub profile: Profile,
    /// TOML config file layered over the profile defaults.
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Override one key: `--set learn.ppo.learning_rate=3e-4` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// One of the task's reference-motion styles (`physhsi list` shows them); its overrides
    /// come before `--set`.
    #[arg(long)]
    pub style: Option<String>,
}

impl ConfigLayers {
    /// The effective settings of `task`, with `extra` `key=value` overrides after the user's.
    pub fn settings(&self, task: &dyn Task, extra: &[String]) -> anyhow::Result<RunSettings> {
        let mut sets = Vec::new();
        for s in self.style_overrides(task)?.iter().chain(&self.sets).chain(extra) {
            sets.push(config::parse_set(s)?);
        }
        Ok(RunSettings::build(task, self.profile, self.config.as_deref(), &sets)?)
    }

    /// The overrides of the `--style` asked for (none without one); an error naming the
    /// task's styles when it has no such style.
    fn style_overrides(&self, task: &dyn Task) -> anyhow::Result<Vec<String>> {
        let Some(name) = &self.style else { return Ok(Vec::new()) };
        let styles = task.styles();
        match styles.iter().find(|s| &s.name == name) {
            Some(style) => Ok(style.overrides.clone()),
            None if styles.is_empty() => anyhow::bail!("--style {name}: this task offers no styles"),
            None => {
                let names: Vec<&str> = styles.iter().map(|s| s.name.as_str()).collect();
                anyhow::bail!("--style {name}: no such style of this task (its styles: {})", names.join(", "))
            }
        }
    }
}

/// Every section of a run, deserialized.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// The recipe the defaults came from.
    pub profile: Profile,
    /// Simulator.
    pub sim: SimConfig,
    /// Domain randomization.
    pub randomization: DomainRandomization,
    /// Task environment.
    pub env: EnvConfig,
    /// The actor's and the critic's inputs.
    pub observation: ObservationConfig,
    /// Regularization reward terms.
    pub regularization: RegularizationConfig,
    /// The reference-tracking shaping term.
    pub tracking: TrackingConfig,
    /// Learner.
    pub learn: LearnConfig,
    /// Deployment runtime.
    pub deploy: DeployConfig,
    /// The task's own section, for [`Task::build`].
    pub task: Table,
    /// The whole effective table (printed, stored in checkpoints and recordings).
    pub effective: Table,
}

/// The defaults of every section for `profile`.
pub fn default_table(task: &dyn Task, profile: Profile) -> Result<Table, ConfigError> {
    let mut t = Table::new();
    t.insert("profile".into(), Value::String(profile.as_str().into()));
    t.insert("sim".into(), Value::Table(config::to_table("sim", &SimConfig::for_profile(profile))?));
    t.insert(
        "randomization".into(),
        Value::Table(config::to_table("randomization", &DomainRandomization::for_profile(profile))?),
    );
    t.insert("env".into(), Value::Table(config::to_table("env", &EnvConfig::for_profile(profile))?));
    t.insert(
        "observation".into(),
        Value::Table(config::to_table("observation", &ObservationConfig::for_profile(profile))?),
    );
    let mut rewards = Table::new();
    rewards.insert(
        "regularization".into(),
        Value::Table(config::to_table(
            "rewards.regularization",
            &RegularizationConfig::for_profile(profile),
        )?),
    );
    rewards.insert(
        "tracking".into(),
        Value::Table(config::to_table("rewards.tracking", &TrackingConfig::default())?),
    );
    t.insert("rewards".into(), Value::Table(rewards));
    t.insert("learn".into(), Value::Table(config::to_table("learn", &LearnConfig::for_profile(profile))?));
    t.insert("deploy".into(), Value::Table(config::to_table("deploy", &DeployConfig::default())?));
    let task_table = task
        .default_config(profile)
        .map_err(|e| ConfigError::Invalid { section: "task".into(), message: e.to_string() })?;
    t.insert("task".into(), Value::Table(task_table));
    Ok(t)
}

impl RunSettings {
    /// Layers the profile defaults, `file` and `sets` (already parsed `key=value` pairs).
    pub fn build(
        task: &dyn Task,
        fallback: Profile,
        file: Option<&Path>,
        sets: &[(String, Value)],
    ) -> Result<Self, ConfigError> {
        let file_table = file.map(config::read_file).transpose()?;
        let profile = config::requested_profile(file_table.as_ref(), sets, fallback)?;
        let mut defaults = default_table(task, profile)?;
        for expr in task.default_overrides(profile) {
            let (key, value) = config::parse_set(&expr)?;
            config::merge_strict(&mut defaults, &config::nest(&key, value), "", "the task's defaults")?;
        }
        let effective = config::layered(defaults, file.zip(file_table.as_ref()), sets)?;
        let rewards: Table = config::section(&effective, "rewards")?;
        Ok(Self {
            profile,
            sim: config::section(&effective, "sim")?,
            randomization: config::section(&effective, "randomization")?,
            env: config::section(&effective, "env")?,
            observation: config::section(&effective, "observation")?,
            regularization: config::section(&rewards, "regularization")?,
            tracking: config::section(&rewards, "tracking")?,
            learn: config::section(&effective, "learn")?,
            deploy: config::section(&effective, "deploy")?,
            task: config::section(&effective, "task")?,
            effective,
        })
    }

    /// The effective configuration as TOML text, f32 values in their shortest form.
    pub fn to_toml(&self) -> String {
        let mut table = self.effective.clone();
        physhsi_profile::layering::shorten_f32_floats(&mut table);
        toml::to_string_pretty(&table).unwrap_or_else(|e| format!("# cannot print the configuration: {e}\n"))
    }
}
