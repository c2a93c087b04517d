//! `fixture_stand`: a task crate outside `core`, used to prove that third-party tasks register
//! and run through the public API alone. The G1 should keep its pelvis at standing height on flat
//! ground; there is no scene object and no style reward.

use physhsi_core::Profile;
use physhsi_core::env::default_state;
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::sim::World;
use physhsi_core::task::{
    BuildContext, Mask, Reward, RewardGroup, Snapshot, Task, TaskBuild, TaskEnv, Termination, WeightedReward,
};
use physhsi_math::{Quat, Vec3};
use rand_chacha::ChaCha8Rng;

/// Registered name.
pub const NAME: &str = "fixture_stand";

/// The fixture task.
#[derive(Debug, Clone, Copy, Default)]
pub struct FixtureStand;

physhsi_core::register_task!(
    NAME,
    "test fixture: keep the pelvis at standing height (third-party crate)",
    || { Box::new(FixtureStand) }
);

/// exp(−5·|z_pelvis − target|).
#[derive(Debug, Clone, Copy)]
pub struct PelvisHeight {
    /// Target pelvis height (m).
    pub target: f32,
}

impl Reward for PelvisHeight {
    fn name(&self) -> &str {
        "pelvis_height"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        (-5.0 * (s.base.pos.z - self.target).abs()).exp()
    }
}

/// One environment of the fixture: default-pose resets on flat ground, no scene object.
struct StandEnv {
    reset: physhsi_core::env::ResetConfig,
}

impl TaskEnv for StandEnv {
    fn build_scene(&mut self, _world: &mut World) -> anyhow::Result<()> {
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let h = world.config().default_root_height;
        let state = default_state(world, Vec3::new(0.0, 0.0, h), Quat::identity(), &self.reset, rng);
        world.write_robot_state(&state)?;
        Ok(())
    }

    fn observed_objects(&mut self) -> Vec<(&str, &mut dyn Mask)> {
        Vec::new()
    }

    fn amp_object(&self, _s: &Snapshot) -> Option<ObjectPose> {
        None
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        (s.base.pos.z < 0.35).then_some("fell")
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        out[0] = s.base.pos.z;
    }
}

impl Task for FixtureStand {
    fn default_config(&self, _profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::toml! {
            episode_length_s = 2.0
            target_height = 0.75
        })
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let target = ctx.config.get("target_height").and_then(toml::Value::as_float).unwrap_or(0.75) as f32;
        let episode =
            ctx.config.get("episode_length_s").and_then(toml::Value::as_float).unwrap_or(2.0) as f32;
        let reset = ctx.reset.clone();
        Ok(TaskBuild::new(episode, move |_| Ok(Box::new(StandEnv { reset: reset.clone() }) as _))
            .reward(WeightedReward::new(PelvisHeight { target }, 1.0))
            .info(["pelvis_z"]))
    }
}
