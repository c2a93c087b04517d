//! The velocity command c = (v_x, v_y, ω_z) a stylized-locomotion episode follows (paper
//! appendix "Stylized Locomotion", spec §4.6): drawn uniformly from the style's ranges at every
//! reset and every `resample_s` seconds of the episode; a linear command of speed at most
//! `lin_zero_below` becomes (0, 0) and a yaw rate of at most `ang_zero_below` becomes 0, so that
//! standing still and walking straight are commanded too.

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
}

impl Default for CommandConfig {
    fn default() -> Self {
        Self { resample_s: 8.0, lin_zero_below: 0.2, ang_zero_below: 0.2 }
    }
}

impl CommandConfig {
    /// Checks the values; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        check_non_negative([
            ("task.command.lin_zero_below", self.lin_zero_below),
            ("task.command.ang_zero_below", self.ang_zero_below),
        ])?;
        physhsi_core::config::check_positive([("task.command.resample_s", self.resample_s)])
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
