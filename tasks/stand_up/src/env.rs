//! The per-environment part of stand_up: seated starts (default pose, stable sitting poses) and
//! loco starts, the goal marker, termination, and the two-stage success test.

use crate::config::StandUpConfig;
use crate::rewards::{CHAIR, TARGET};
use crate::scene::{default_chair, loco_chair, seated_root, stable_start, target};
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::motion::rsi::StablePose;
use physhsi_core::sim::{ObjectId, World};
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::placement::{PlatformPlacement, platform_pose};
use physhsi_core::task::reset::{ResetConfig, default_state, noisy_joints, reference_state};
use physhsi_core::task::{Snapshot, TaskEnv, Termination};
use physhsi_math::{Quat, Vec3, heading};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Info values stand_up reports every step.
pub const INFO_NAMES: [&str; 3] = ["target_distance", "pelvis_height", "stood_up"];

/// Largest lift (m) a seated start may need to leave the seat and the ground. Our boxes are not
/// the release's convex hulls (`tests/tests/stable_sitting.rs`), and on seats below ≈ 0.28 m the
/// seated default pose, its pelvis 0.2 m above the seat as the release places it, has its feet
/// 0.12–0.16 m inside the ground: unlifted, 5 of 24 such starts blew up at once (penetration
/// > 0.1 m, `tests/seated_starts.rs`). Lifted, they start with the feet on the ground.
const MAX_START_LIFT_M: f32 = 0.3;

/// Half extent of the goal marker's box (the release's marker: a 0.1 m sphere at scale 0.5).
const MARKER_HALF: f32 = 0.05;

/// The reference data of the resets.
pub struct Motion {
    /// Hybrid choice between reference and default starts, over the loco and standup skills.
    pub rsi: HybridRsi,
    /// Index of the standup skill: its draws are replaced by a stable sitting pose.
    pub stand_skill: Option<usize>,
    /// The stable sitting poses.
    pub stable_poses: Vec<StablePose>,
}

/// One stand_up environment.
pub struct StandUpEnv {
    cfg: StandUpConfig,
    reset_cfg: ResetConfig,
    motion: Option<Arc<Motion>>,
    chair: Option<ObjectId>,
    marker: Option<ObjectId>,
    placement: PlatformPlacement,
    reference_reset: bool,
    stood_up: bool,
    reached: bool,
}

impl StandUpEnv {
    /// An environment with `cfg`; `motion` enables reference starts.
    pub fn new(cfg: StandUpConfig, reset_cfg: ResetConfig, motion: Option<Arc<Motion>>) -> Self {
        let placement = PlatformPlacement { seat: Vec3::new(0.0, 0.0, 0.45), yaw: 0.0, size: [0.5, 0.5] };
        Self {
            cfg,
            reset_cfg,
            motion,
            chair: None,
            marker: None,
            placement,
            reference_reset: false,
            stood_up: false,
            reached: false,
        }
    }

    /// The robot state of this reset and the chair it goes with.
    fn draw_start(&mut self, world: &World, rng: &mut ChaCha8Rng) -> physhsi_core::sim::RobotStateWrite {
        let motion = self.motion.clone();
        let drawn = motion.as_ref().and_then(|m| m.rsi.draw(rng).map(|d| (m, d)));
        self.reference_reset = drawn.is_some();
        let scene = &self.cfg.scene;
        match drawn {
            Some((m, d)) if Some(d.skill) == m.stand_skill && !m.stable_poses.is_empty() => {
                let pose = &m.stable_poses[rng.random_range(0..m.stable_poses.len())];
                let (mut robot, chair) = stable_start(scene, pose, rng);
                robot.q = noisy_joints(
                    &robot.q,
                    world,
                    self.reset_cfg.joint_noise,
                    self.reset_cfg.joint_soft_limit,
                    rng,
                );
                self.placement = chair;
                robot
            }
            Some((_, d)) => {
                let robot = reference_state(world, &d.state, Vec3::zeros(), &self.reset_cfg, rng);
                self.placement = loco_chair(scene, [robot.root_pos.x, robot.root_pos.y], rng);
                robot
            }
            None => {
                self.placement = default_chair(scene, rng);
                let (pos, rot) = seated_root(scene, &self.placement);
                default_state(world, pos, rot, &self.reset_cfg, rng)
            }
        }
    }

    /// Whether the episode so far meets the paper's test: risen above the success height, then
    /// within the success distance of the goal.
    pub fn succeeded(&self) -> bool {
        self.reached
    }
}

impl TaskEnv for StandUpEnv {
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()> {
        let (t, p) = (self.cfg.scene.thickness, self.placement);
        self.chair = Some(world.add_static_box(CHAIR, p.half_extents(t), p.box_centre(t), p.rotation())?);
        let half = Vec3::repeat(MARKER_HALF);
        let marker = world.add_static_box(TARGET, half, Vec3::new(4.0, 0.0, 0.75), Quat::identity())?;
        // Visual only, as the release's marker: it neither moves nor collides.
        world.set_object_enabled(marker, false)?;
        self.marker = Some(marker);
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let (chair, marker) = match (self.chair, self.marker) {
            (Some(c), Some(m)) => (c, m),
            _ => anyhow::bail!("stand_up: the scene was never built"),
        };
        let robot = self.draw_start(world, rng);
        self.placement.apply(world, chair, self.cfg.scene.thickness)?;
        world.write_robot_state(&robot)?;
        // Seated starts begin a few centimetres inside the seat or the ground with our shapes;
        // lifted out, they do not start with the contact solver's kick. A start that cannot be
        // lifted within the limit is left to the solver.
        let _ = world.lift_out_of_scene(MAX_START_LIFT_M);
        let goal = target(&self.cfg.scene, robot.root_pos, heading(&robot.root_rot), rng);
        let zero = Vec3::zeros();
        world.set_object_pose(marker, goal, Quat::identity(), zero, zero)?;
        self.stood_up = false;
        self.reached = false;
        Ok(())
    }

    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose> {
        platform_pose(s, CHAIR)
    }

    fn amp_marker(&self, s: &Snapshot) -> Option<Vec3> {
        s.object(TARGET).map(|t| t.pose.pos)
    }

    fn advance(&mut self, s: &Snapshot) {
        self.stood_up |= s.base.pos.z > self.cfg.success.height;
        let near = s
            .object(TARGET)
            .is_some_and(|t| (t.pose.pos - s.base.pos).xy().norm() < self.cfg.success.distance);
        self.reached |= self.stood_up && near;
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        self.cfg.termination.check(s)
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        out[0] = s.object(TARGET).map_or(0.0, |t| (t.pose.pos - s.base.pos).xy().norm());
        out[1] = s.base.pos.z;
        out[2] = if self.stood_up { 1.0 } else { 0.0 };
    }

    fn success(&self, _s: &Snapshot) -> Option<bool> {
        Some(self.succeeded())
    }

    fn started_from_reference(&self) -> bool {
        self.reference_reset
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_core::task::{ObjectSnapshot, Pose};

    fn env() -> StandUpEnv {
        StandUpEnv::new(StandUpConfig::for_profile(Profile::Paper), ResetConfig::default(), None)
    }

    /// A robot with its pelvis at `(x, 0, z)` and the goal at (3, 0, 0.75).
    fn at(x: f32, z: f32) -> Snapshot {
        let mut s = resting_snapshot();
        s.objects.push(ObjectSnapshot {
            name: TARGET.into(),
            pose: Pose::new(Vec3::new(3.0, 0.0, 0.75), Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: Vec3::repeat(MARKER_HALF),
            enabled: false,
        });
        s.base.pos = Vec3::new(x, 0.0, z);
        s
    }

    /// The paper's test: base height above 0.72 m, *then* the goal within 0.3 m.
    #[test]
    fn success_needs_standing_up_then_reaching_the_goal() {
        let mut e = env();
        e.advance(&at(0.0, 0.5));
        assert_eq!(e.success(&at(0.0, 0.5)), Some(false), "still seated");
        e.advance(&at(0.2, 0.75));
        assert_eq!(e.success(&at(0.2, 0.75)), Some(false), "standing, 2.8 m from the goal");
        e.advance(&at(2.75, 0.7));
        assert_eq!(e.success(&at(2.75, 0.7)), Some(true), "stood up earlier, now 0.25 m from the goal");
        // Once reached, the episode counts as a success even if the robot walks on.
        e.advance(&at(4.0, 0.7));
        assert_eq!(e.success(&at(4.0, 0.7)), Some(true));
    }

    #[test]
    fn reaching_the_goal_without_having_stood_up_is_no_success() {
        let mut e = env();
        // Never above 0.72 m (a crouching walk).
        e.advance(&at(2.8, 0.7));
        assert_eq!(e.success(&at(2.8, 0.7)), Some(false));
        // 0.31 m away after standing: not yet.
        e.advance(&at(2.69, 0.8));
        assert_eq!(e.success(&at(2.69, 0.8)), Some(false));
    }

    #[test]
    fn info_reports_the_goal_distance_height_and_stage() {
        let mut e = env();
        let s = at(1.0, 0.8);
        e.advance(&s);
        let mut out = [0.0; 3];
        e.info(&s, &mut out);
        assert_eq!(out, [2.0, 0.8, 1.0]);
    }
}
