//! The velocity command c = (v_x, v_y, ω_z) a stylized-locomotion episode follows (paper
//! appendix "Stylized Locomotion", spec §4.6): drawn uniformly from the style's ranges at every
//! reset and every `resample_s` seconds of the episode; a linear command of speed at most
//! `lin_zero_below` becomes (0, 0) and a yaw rate of at most `ang_zero_below` becomes 0, so that
//! standing still and walking straight are commanded too. A `script` replaces the draws with a
//! fixed sequence of (duration, command) steps, the same in every episode (for evaluation).

use crate::style::Style;
use physhsi_core::config::check_non_negative;
use physhsi_core::task::kit::random::{Range, uniform};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// How commands are drawn (`[task.command]`; the release's values, spec §4.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandConfig {
    /// Seconds between draws within an episode (8 s).
    pub resample_s: f32,
    /// A linear command with ‖(v_x, v_y)‖ ≤ this (m/s) is zeroed (0.2).
    pub lin_zero_below: f32,
    /// A yaw-rate command with |ω_z| ≤ this (rad/s) is zeroed (0.2).
    pub ang_zero_below: f32,
    /// A fixed command sequence instead of the draws (`[[task.command.script]]`); the last
    /// command holds after its end. Empty (the default): random draws.
    #[serde(default)]
    pub script: Vec<ScriptStep>,
}

/// One step of a command script.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptStep {
    /// How long the command holds (s).
    pub duration_s: f32,
    /// (v_x, v_y, ω_z) in m/s and rad/s, pelvis frame; used as given (no zeroing).
    pub command: [f32; 3],
}

impl Default for CommandConfig {
    fn default() -> Self {
        Self { resample_s: 8.0, lin_zero_below: 0.2, ang_zero_below: 0.2, script: Vec::new() }
    }
}

impl CommandConfig {
    /// Checks the values; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        check_non_negative([
            ("task.command.lin_zero_below", self.lin_zero_below),
            ("task.command.ang_zero_below", self.ang_zero_below),
        ])?;
        physhsi_core::config::check_positive([("task.command.resample_s", self.resample_s)])?;
        for (i, step) in self.script.iter().enumerate() {
            anyhow::ensure!(
                step.duration_s.is_finite() && step.duration_s > 0.0,
                "task.command.script[{i}].duration_s = {}: expected a finite number of seconds > 0",
                step.duration_s
            );
            anyhow::ensure!(
                step.command.iter().all(|v| v.is_finite() && v.abs() <= 10.0),
                "task.command.script[{i}].command = {:?}: expected three finite values within ±10",
                step.command
            );
        }
        Ok(())
    }
}

/// Draws commands from a style's ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandSampler {
    ranges: [Range; 3],
    cfg: CommandConfig,
}

impl CommandSampler {
    /// Commands in `style`'s ranges, drawn as `cfg` says.
    pub fn new(style: &Style, cfg: CommandConfig) -> Self {
        Self { ranges: [style.lin_vel_x, style.lin_vel_y, style.ang_vel_z], cfg }
    }

    /// The command an episode starts with.
    pub fn start(&self, rng: &mut impl Rng) -> [f32; 3] {
        match self.cfg.script.first() {
            Some(step) => step.command,
            None => self.draw(rng),
        }
    }

    /// The command after `step` control steps of `dt` s, given the one in force: the script's
    /// step at that time, or a new draw when one is due.
    pub fn next(&self, step: u32, dt: f32, current: [f32; 3], rng: &mut impl Rng) -> [f32; 3] {
        if !self.cfg.script.is_empty() {
            return self.scripted(step as f32 * dt);
        }
        if self.due(step, dt) { self.draw(rng) } else { current }
    }

    /// The script's command at episode time `t` (the last one after the script's end).
    fn scripted(&self, t: f32) -> [f32; 3] {
        let mut end = 0.0;
        for step in &self.cfg.script {
            end += step.duration_s;
            if t < end {
                return step.command;
            }
        }
        self.cfg.script.last().map_or([0.0; 3], |s| s.command)
    }

    /// One command (v_x, v_y, ω_z) with the zeroing rules applied.
    pub fn draw(&self, rng: &mut impl Rng) -> [f32; 3] {
        let [x, y, w] = self.ranges.map(|r| uniform(rng, r));
        self.zeroed([x, y, w])
    }

    /// `c` with the zeroing rules applied.
    pub fn zeroed(&self, [x, y, w]: [f32; 3]) -> [f32; 3] {
        let lin = if x.hypot(y) <= self.cfg.lin_zero_below { [0.0, 0.0] } else { [x, y] };
        let ang = if w.abs() <= self.cfg.ang_zero_below { 0.0 } else { w };
        [lin[0], lin[1], ang]
    }

    /// Whether a new command is due after `step` control steps of `dt` s.
    pub fn due(&self, step: u32, dt: f32) -> bool {
        let every = (self.cfg.resample_s / dt).round().max(1.0) as u32;
        step > 0 && step.is_multiple_of(every)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;

    fn sampler() -> CommandSampler {
        CommandSampler::new(&Style::built_in("dinosaur").unwrap(), CommandConfig::default())
    }

    #[test]
    fn slow_linear_and_small_yaw_commands_are_zeroed() {
        let s = sampler();
        assert_eq!(s.zeroed([0.1, 0.15, 0.3]), [0.0, 0.0, 0.3], "‖(0.1, 0.15)‖ = 0.18 ≤ 0.2");
        assert_eq!(s.zeroed([0.15, 0.15, 0.2]), [0.15, 0.15, 0.0], "‖·‖ = 0.212 > 0.2; |ω| = 0.2 ≤ 0.2");
        assert_eq!(s.zeroed([-0.5, 0.0, -0.45]), [-0.5, 0.0, -0.45]);
    }

    #[test]
    fn commands_are_resampled_every_eight_seconds_of_the_episode() {
        let s = sampler();
        let due: Vec<u32> = (0..1001).filter(|&k| s.due(k, 0.02)).collect();
        assert_eq!(due, [400, 800]);
    }

    #[test]
    fn the_draws_cover_the_ranges_and_both_zeroed_cases() {
        let s = sampler();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let draws: Vec<[f32; 3]> = (0..4000).map(|_| s.draw(&mut rng)).collect();
        let max_x = draws.iter().map(|c| c[0]).fold(0.0f32, f32::max);
        assert!(max_x > 0.78, "v_x reaches the range's end: {max_x}");
        let lin_zero = draws.iter().filter(|c| c[0] == 0.0 && c[1] == 0.0).count() as f64 / 4000.0;
        let ang_zero = draws.iter().filter(|c| c[2] == 0.0).count() as f64 / 4000.0;
        // P(‖v‖ ≤ 0.2) = π·0.2² / 1.6² ≈ 0.049; P(|ω| ≤ 0.2) = 0.4.
        assert!((0.035..0.065).contains(&lin_zero), "{lin_zero}");
        assert!((0.37..0.43).contains(&ang_zero), "{ang_zero}");
    }

    #[test]
    fn a_script_replaces_the_draws_and_holds_its_last_command() {
        let step = |d: f32, c: [f32; 3]| ScriptStep { duration_s: d, command: c };
        let cfg = CommandConfig {
            script: vec![step(1.0, [0.5, 0.0, 0.0]), step(0.5, [0.0, 0.1, 0.3])],
            ..CommandConfig::default()
        };
        cfg.validate().unwrap();
        let s = CommandSampler::new(&Style::built_in("dinosaur").unwrap(), cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert_eq!(s.start(&mut rng), [0.5, 0.0, 0.0]);
        let at = |k: u32, rng: &mut rand_chacha::ChaCha8Rng| s.next(k, 0.02, [9.0; 3], rng);
        assert_eq!(at(49, &mut rng), [0.5, 0.0, 0.0]);
        // Scripted commands are used as given: (0, 0.1) is below the zeroing speed.
        assert_eq!(at(50, &mut rng), [0.0, 0.1, 0.3]);
        assert_eq!(at(500, &mut rng), [0.0, 0.1, 0.3]);
        let bad = CommandConfig { script: vec![step(0.0, [0.0; 3])], ..CommandConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("task.command.script[0].duration_s"));
    }

    #[test]
    fn without_a_script_the_command_changes_only_when_due() {
        let s = sampler();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        assert_eq!(s.next(399, 0.02, [0.7, 0.0, 0.0], &mut rng), [0.7, 0.0, 0.0]);
        assert_ne!(s.next(400, 0.02, [0.7, 0.0, 0.0], &mut rng), [0.7, 0.0, 0.0]);
    }

    proptest! {
        #[test]
        fn every_draw_is_in_range_and_zeroed(seed in any::<u64>()) {
            let s = sampler();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let [x, y, w] = s.draw(&mut rng);
            prop_assert!((-0.8..=0.8).contains(&x) && (-0.8..=0.8).contains(&y) && (-0.5..=0.5).contains(&w));
            prop_assert!(x.hypot(y) > 0.2 || (x == 0.0 && y == 0.0));
            prop_assert!(w.abs() > 0.2 || w == 0.0);
        }
    }
}
