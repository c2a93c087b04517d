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
    /// The upright spring on the pelvis during training and its schedule (off by default; the
    /// paper has none).
    #[serde(default)]
    pub assist: AssistConfig,
}

/// Largest stable `upright_damping · sim.dt` (N·m·s²/rad): 10 N·m·s/rad at the release's 5 ms
/// substep (measured, [`AssistConfig::validate`]).
pub const MAX_DAMPING_TIMES_DT: f32 = 0.05;

/// Largest `harness` linear damping · `sim.dt` (N·s²/m): 200 N·s/m at the 5 ms substep, the
/// value `physhsi data contact-fidelity` runs stably with (higher was not tried).
pub const MAX_LINEAR_DAMPING_TIMES_DT: f32 = 1.0;

/// A training aid, not in the paper: an upright spring on the pelvis
/// ([`physhsi_sim::UprightAssist`]) and/or a harness that carries the pelvis along the clip the
/// episode re-enacts ([`physhsi_sim::PelvisHarness`]), at full strength until the run has taken
/// `full_until_env_steps` env steps, then weakened linearly to nothing at `zero_at_env_steps`
/// ("helping hand" curricula, e.g. HoST's pulling force for standing up). The strength follows
/// the learner's env-step count ([`physhsi_learn::env::VecEnv::set_training_progress`]), so a
/// resumed run continues the schedule; evaluation, benchmarks of the simulator and deployment
/// never apply it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AssistConfig {
    /// Torque per radian of pelvis tilt at full strength (N·m/rad); 0 = off.
    pub upright_stiffness: f32,
    /// Torque per rad/s of pelvis roll and pitch rate at full strength (N·m·s/rad).
    pub upright_damping: f32,
    /// The harness's gains at full strength: stiffness (N/m), damping (N·s/m), angular
    /// stiffness (N·m/rad), angular damping (N·m·s/rad); all 0 = off. Its target is the pelvis
    /// of the clip the episode re-enacts ([`crate::task::TaskEnv::tracked_clip`]) one control
    /// step ahead (the clip's last frame once it has ended), the clip's path carried over to
    /// where the episode started; episodes that follow no clip get none.
    pub harness: [f32; 4],
    /// How much of the schedule's strength each episode's harness gets.
    pub harness_per_episode: HarnessShare,
    /// Env steps (all envs together) at full strength.
    pub full_until_env_steps: u64,
    /// Env steps at which the strength has fallen linearly to 0.
    pub zero_at_env_steps: u64,
}

/// The share of the schedule's harness strength an episode gets
/// ([`AssistConfig::harness_per_episode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HarnessShare {
    /// Every episode gets the schedule's strength.
    Full,
    /// Each episode draws its share from U(0, 1) at its reset (domain randomization of the
    /// aid): at every stage of training some episodes are nearly unassisted, so a policy that
    /// leans on the harness loses in them, and one that needs no harness is best in all.
    Uniform,
}

impl HarnessShare {
    /// The share for a new episode; draws from `rng` only for [`HarnessShare::Uniform`].
    pub fn draw(self, rng: &mut impl rand::Rng) -> f32 {
        match self {
            Self::Full => 1.0,
            Self::Uniform => rng.random::<f32>(),
        }
    }
}

impl Default for AssistConfig {
    fn default() -> Self {
        Self {
            upright_stiffness: 0.0,
            upright_damping: 0.0,
            harness: [0.0; 4],
            harness_per_episode: HarnessShare::Full,
            full_until_env_steps: 0,
            zero_at_env_steps: 0,
        }
    }
}

impl AssistConfig {
    /// Whether the config applies any assistance at all.
    pub fn enabled(&self) -> bool {
        (self.gains().is_active() || self.harness.iter().any(|g| *g != 0.0)) && self.zero_at_env_steps > 0
    }

    /// The full-strength gains.
    pub fn gains(&self) -> physhsi_sim::UprightAssist {
        physhsi_sim::UprightAssist { stiffness: self.upright_stiffness, damping: self.upright_damping }
    }

    /// The strength in [0, 1] after `env_steps` env steps of training.
    pub fn strength(&self, env_steps: u64) -> f32 {
        if !self.enabled() || env_steps >= self.zero_at_env_steps {
            0.0
        } else if env_steps <= self.full_until_env_steps {
            1.0
        } else {
            let span = (self.zero_at_env_steps - self.full_until_env_steps) as f64;
            (1.0 - (env_steps - self.full_until_env_steps) as f64 / span) as f32
        }
    }

    /// Checks the gains against the physics substep `dt` (s) and the schedule; the error names
    /// the key. The damping is explicit, on the pelvis alone: measured on the G1 at dt = 5 ms,
    /// 10 N·m·s/rad is stable and 20 throws the robot over, so `upright_damping · dt` may not
    /// exceed [`MAX_DAMPING_TIMES_DT`].
    pub fn validate(&self, dt: f32) -> anyhow::Result<()> {
        crate::config::check_non_negative([
            ("env.assist.upright_stiffness", self.upright_stiffness),
            ("env.assist.upright_damping", self.upright_damping),
            ("env.assist.harness[0] (stiffness)", self.harness[0]),
            ("env.assist.harness[1] (damping)", self.harness[1]),
            ("env.assist.harness[2] (angular stiffness)", self.harness[2]),
            ("env.assist.harness[3] (angular damping)", self.harness[3]),
        ])?;
        anyhow::ensure!(
            self.harness[3] * dt <= MAX_DAMPING_TIMES_DT
                && self.harness[1] * dt <= MAX_LINEAR_DAMPING_TIMES_DT,
            "env.assist.harness = {:?}: with sim.dt = {dt} s the explicit damping on the pelvis is unstable (expected at most {} N·s/m and {} N·m·s/rad)",
            self.harness,
            MAX_LINEAR_DAMPING_TIMES_DT / dt,
            MAX_DAMPING_TIMES_DT / dt
        );
        anyhow::ensure!(
            self.upright_damping * dt <= MAX_DAMPING_TIMES_DT,
            "env.assist.upright_damping = {}: with sim.dt = {dt} s the explicit damping on the pelvis is unstable (expected at most {} N·m·s/rad)",
            self.upright_damping,
            MAX_DAMPING_TIMES_DT / dt
        );
        anyhow::ensure!(
            self.zero_at_env_steps >= self.full_until_env_steps,
            "env.assist.zero_at_env_steps = {} is before env.assist.full_until_env_steps = {} (expected the end of the schedule after its full-strength part)",
            self.zero_at_env_steps,
            self.full_until_env_steps
        );
        Ok(())
    }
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
            assist: AssistConfig::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assist_strength_holds_then_falls_linearly_to_zero() {
        let a = AssistConfig {
            upright_stiffness: 300.0,
            upright_damping: 40.0,
            full_until_env_steps: 1_000,
            zero_at_env_steps: 3_000,
            ..Default::default()
        };
        assert_eq!(a.strength(0), 1.0);
        assert_eq!(a.strength(1_000), 1.0);
        assert!((a.strength(1_500) - 0.75).abs() < 1e-6);
        assert!((a.strength(2_999) - 0.0005).abs() < 1e-6);
        assert_eq!(a.strength(3_000), 0.0);
        assert_eq!(a.strength(10_000), 0.0);
        assert_eq!(AssistConfig::default().strength(0), 0.0);
        assert_eq!(AssistConfig { upright_stiffness: 0.0, upright_damping: 0.0, ..a }.strength(0), 0.0);
    }

    #[test]
    fn a_uniform_harness_share_is_drawn_per_episode_and_a_full_one_draws_nothing() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let shares: Vec<f32> = (0..4000).map(|_| HarnessShare::Uniform.draw(&mut rng)).collect();
        assert!(shares.iter().all(|s| (0.0..1.0).contains(s)));
        let mean = shares.iter().sum::<f32>() / shares.len() as f32;
        assert!((mean - 0.5).abs() < 0.02, "mean share {mean}");
        let below = shares.iter().filter(|s| **s < 0.1).count() as f32 / shares.len() as f32;
        assert!((below - 0.1).abs() < 0.02, "share of nearly unassisted episodes {below}");
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = a.clone();
        assert_eq!(HarnessShare::Full.draw(&mut a), 1.0);
        assert_eq!(rand::Rng::random::<u64>(&mut a), rand::Rng::random::<u64>(&mut b), "Full took a draw");
        let cfg: AssistConfig = toml::from_str("harness_per_episode = \"uniform\"").unwrap();
        assert_eq!(cfg.harness_per_episode, HarnessShare::Uniform);
        assert!(toml::from_str::<AssistConfig>("harness_per_episode = \"half\"").is_err());
    }

    #[test]
    fn the_harness_alone_enables_the_assist_and_its_damping_is_bounded() {
        let a = AssistConfig {
            harness: [2000.0, 200.0, 500.0, 10.0],
            zero_at_env_steps: 10,
            ..Default::default()
        };
        assert!(a.enabled() && a.validate(0.005).is_ok());
        let e = AssistConfig { harness: [2000.0, 400.0, 500.0, 10.0], ..a }
            .validate(0.005)
            .unwrap_err()
            .to_string();
        assert!(e.contains("env.assist.harness") && e.contains("200 N·s/m"), "{e}");
        let e = AssistConfig { harness: [-1.0, 0.0, 0.0, 0.0], ..a }.validate(0.005).unwrap_err().to_string();
        assert!(e.contains("env.assist.harness[0]"), "{e}");
    }

    #[test]
    fn assist_validation_names_the_key() {
        let bad = AssistConfig { upright_stiffness: -1.0, ..AssistConfig::default() };
        assert!(bad.validate(0.005).unwrap_err().to_string().contains("env.assist.upright_stiffness"));
        let backwards =
            AssistConfig { full_until_env_steps: 10, zero_at_env_steps: 5, ..AssistConfig::default() };
        assert!(backwards.validate(0.005).unwrap_err().to_string().contains("env.assist.zero_at_env_steps"));
        let unstable = AssistConfig { upright_damping: 20.0, ..AssistConfig::default() };
        let e = unstable.validate(0.005).unwrap_err().to_string();
        assert!(e.contains("env.assist.upright_damping = 20") && e.contains("at most 10"), "{e}");
        AssistConfig { upright_damping: 10.0, ..AssistConfig::default() }.validate(0.005).unwrap();
        AssistConfig::default().validate(0.005).unwrap();
    }
}
