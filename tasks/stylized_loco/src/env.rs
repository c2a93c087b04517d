//! The per-environment part of stylized_loco: its ground (a fresh rough map or the plane,
//! [`crate::terrain`]), hybrid starts (default pose, or a
//! state of the style's clips), the velocity command drawn at every start and every 8 s, and the
//! release's termination.

use crate::command::CommandSampler;
use crate::config::StylizedLocoConfig;
use crate::rewards::command;
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::sim::World;
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::reset::{ResetConfig, default_root, default_state, reference_state};
use physhsi_core::task::{Snapshot, TaskEnv, Termination};
use physhsi_math::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Info values stylized_loco reports every step: the commanded planar speed, the planar
/// velocity and yaw-rate errors (pelvis frame), and the commanded and measured velocities
/// (`command_<name>` beside `<name>`: the evaluation draws each pair in one panel).
pub const INFO_NAMES: [&str; 9] = [
    "command_speed",
    "lin_vel_error",
    "ang_vel_error",
    "command_vel_x",
    "vel_x",
    "command_vel_y",
    "vel_y",
    "command_yaw_rate",
    "yaw_rate",
];

/// One stylized_loco environment.
pub struct StyleLocoEnv {
    cfg: StylizedLocoConfig,
    reset_cfg: ResetConfig,
    rsi: Option<Arc<HybridRsi>>,
    sampler: CommandSampler,
    command: [f32; 3],
    /// The episode's own stream for the command draws (seeded from the reset's).
    command_rng: ChaCha8Rng,
    reference_reset: bool,
    tracked: Option<(usize, f32)>,
}

impl StyleLocoEnv {
    /// An environment with `cfg`, commands from `sampler`; `rsi` enables reference starts.
    pub fn new(
        cfg: StylizedLocoConfig,
        reset_cfg: ResetConfig,
        sampler: CommandSampler,
        rsi: Option<Arc<HybridRsi>>,
    ) -> Self {
        Self {
            cfg,
            reset_cfg,
            rsi,
            sampler,
            command: [0.0; 3],
            command_rng: ChaCha8Rng::seed_from_u64(0),
            reference_reset: false,
            tracked: None,
        }
    }

    /// The command the episode follows now.
    pub fn command(&self) -> [f32; 3] {
        self.command
    }
}

impl TaskEnv for StyleLocoEnv {
    fn build_scene(&mut self, _world: &mut World) -> anyhow::Result<()> {
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let drawn = self.rsi.as_ref().and_then(|r| r.draw(rng));
        self.reference_reset = drawn.is_some();
        self.tracked = drawn.as_ref().map(|d| (d.state.clip, d.state.time));
        let robot = match drawn {
            Some(d) => reference_state(world, &d.state, Vec3::zeros(), &self.reset_cfg, rng),
            None => {
                let (pos, rot) = default_root(world.config().default_root_height);
                default_state(world, pos, rot, &self.reset_cfg, rng)
            }
        };
        self.cfg.terrain.lay(world, rng)?;
        world.write_robot_state(&robot)?;
        self.cfg.terrain.lift_start(world);
        self.command_rng = ChaCha8Rng::seed_from_u64(rng.random());
        self.command = self.sampler.start(&mut self.command_rng);
        Ok(())
    }

    fn advance(&mut self, s: &Snapshot) {
        self.command = self.sampler.next(s.step, s.dt, self.command, &mut self.command_rng);
    }

    fn task_state(&self) -> Vec<f32> {
        self.command.to_vec()
    }

    fn amp_object(&self, _s: &Snapshot) -> Option<ObjectPose> {
        None
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        self.cfg.termination.check(s)
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        let [cx, cy, cw] = command(s);
        let v = s.base.lin_vel_local();
        let w = s.base.ang_vel_local().z;
        out[..9].copy_from_slice(&[
            cx.hypot(cy),
            (v.x - cx).hypot(v.y - cy),
            (w - cw).abs(),
            cx,
            v.x,
            cy,
            v.y,
            cw,
            w,
        ]);
    }

    fn tracked_clip(&self) -> Option<(usize, f32)> {
        self.tracked
    }

    fn started_from_reference(&self) -> bool {
        self.reference_reset
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::CommandConfig;
    use crate::style::Style;
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;

    fn env() -> StyleLocoEnv {
        let sampler = CommandSampler::new(&Style::built_in("dinosaur").unwrap(), CommandConfig::default());
        StyleLocoEnv::new(
            StylizedLocoConfig::for_profile(Profile::Paper),
            ResetConfig::default(),
            sampler,
            None,
        )
    }

    #[test]
    fn the_command_changes_only_when_a_resampling_is_due() {
        let mut e = env();
        e.command_rng = ChaCha8Rng::seed_from_u64(9);
        e.command = [0.5, 0.0, 0.0];
        let mut s = resting_snapshot();
        for step in [1, 200, 399, 401] {
            s.step = step;
            e.advance(&s);
            assert_eq!(e.command(), [0.5, 0.0, 0.0], "step {step}");
        }
        s.step = 400;
        e.advance(&s);
        assert_ne!(e.command(), [0.5, 0.0, 0.0]);
        assert_eq!(e.task_state(), e.command().to_vec());
    }

    #[test]
    fn info_reports_the_tracking_errors_in_the_pelvis_frame() {
        let e = env();
        let mut s = resting_snapshot();
        s.task_state = vec![0.3, 0.4, 0.2];
        s.base.lin_vel = Vec3::new(0.3, 0.0, 0.0);
        s.base.ang_vel = Vec3::new(0.0, 0.0, -0.1);
        let mut out = [0.0; 9];
        e.info(&s, &mut out);
        let want = [0.5, 0.4, 0.3, 0.3, 0.3, 0.4, 0.0, 0.2, -0.1];
        assert!(out.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6), "{out:?}");
    }

    #[test]
    fn a_low_or_tilted_pelvis_ends_the_episode() {
        let e = env();
        let mut s = resting_snapshot();
        assert_eq!(e.termination(&s), None);
        s.base.pos.z = 0.34;
        assert_eq!(e.termination(&s), Some("pelvis_low"));
        let mut s = resting_snapshot();
        s.base.rot = physhsi_math::Quat::from_axis_angle(&Vec3::x_axis(), 0.6);
        assert_eq!(e.termination(&s), Some("tilt"));
    }
}
