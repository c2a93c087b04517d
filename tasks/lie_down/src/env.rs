//! The per-environment part of lie_down: the bed, hybrid RSI resets (default pose, loco and
//! lieDown clip states), the sit-then-lie stage, termination and the success test.

use crate::config::LieDownConfig;
use crate::scene::{BedPlacement, bed_seat, clip_bed, lying_spot, random_bed};
use crate::stage::{ClipStages, StageTracker};
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::motion::objects::yaw_quat;
use physhsi_core::sim::{ObjectId, RobotStateWrite, World};
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::placement::ClipRelative;
use physhsi_core::task::reset::{ResetConfig, default_root, default_state, reference_state};
use physhsi_core::task::{SceneSet, Snapshot, TaskEnv, Termination};
use physhsi_math::{Quat, Vec3, heading, wrap_angle};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Info values lie_down reports every step.
pub const INFO_NAMES: [&str; 2] = ["bed_distance", "lying_stage"];

/// Largest lift (m) a lieDown clip start may need to leave the bed and the ground: our bed is
/// the release's box, but the robot's collision shapes are boxes, not its hulls (as stand_up's
/// seated starts, whose limit this is).
const MAX_START_LIFT_M: f32 = 0.3;

/// The reference motions and how resets use them.
pub struct Motion {
    /// Reference-state resets (and the motion library they draw from).
    pub rsi: HybridRsi,
    /// Index of the lieDown skill in the library.
    pub lie_skill: Option<usize>,
    /// The stage rule along the lieDown clips, for starts inside them.
    pub clip_stages: ClipStages,
}

/// One lie_down environment.
pub struct LieDownEnv {
    cfg: LieDownConfig,
    reset_cfg: ResetConfig,
    motion: Option<Arc<Motion>>,
    bed: Option<ObjectId>,
    placement: BedPlacement,
    stage: StageTracker,
    reference_reset: bool,
}

impl LieDownEnv {
    /// An environment with `cfg`; `motion` enables reference-state resets and in-distribution
    /// scenes.
    pub fn new(cfg: LieDownConfig, reset_cfg: ResetConfig, motion: Option<Arc<Motion>>) -> Self {
        let placement = BedPlacement { point: Vec3::new(3.0, 0.0, 0.4), yaw: 0.0, size: [1.6, 0.8] };
        Self {
            cfg,
            reset_cfg,
            motion,
            bed: None,
            placement,
            stage: StageTracker::default(),
            reference_reset: false,
        }
    }

    /// The robot state of this reset, with the bed it goes with in `self.placement` (and, for a
    /// lieDown clip start, the clip's stage in `self.stage`).
    fn draw_start(&mut self, world: &World, rng: &mut ChaCha8Rng) -> anyhow::Result<RobotStateWrite> {
        let motion = self.motion.clone();
        let drawn = motion.as_ref().and_then(|m| m.rsi.draw(rng).map(|d| (m, d)));
        self.reference_reset = drawn.is_some();
        let scene = &self.cfg.scene;
        Ok(match drawn {
            Some((m, d)) => {
                let robot = reference_state(world, &d.state, Vec3::zeros(), &self.reset_cfg, rng);
                let xy = [robot.root_pos.x, robot.root_pos.y];
                let from_clip = (Some(d.skill) == m.lie_skill).then_some(d.state.object).flatten();
                self.placement = match from_clip {
                    // The scene after the sampled phase: the bed where the clip lies, and the
                    // stage the clip has reached.
                    Some(bed) => {
                        self.stage = m.clip_stages.tracker_at(&self.cfg.stage, d.state.clip, d.state.time);
                        clip_bed(scene, bed.pos, heading(&bed.rot), xy, rng)
                    }
                    None => random_bed(scene, xy, rng)?,
                };
                robot
            }
            None => {
                let (pos, rot) = default_root(world.config().default_root_height);
                let xy = [pos.x, pos.y];
                let from_data = match (scene.mode, &motion) {
                    (SceneSet::InDistribution, Some(m)) => in_distribution_bed(m, &self.cfg, pos, &rot, rng),
                    _ => None,
                };
                self.placement = match from_data {
                    Some(bed) => bed,
                    None => random_bed(scene, xy, rng)?,
                };
                default_state(world, pos, rot, &self.reset_cfg, rng)
            }
        })
    }

    /// Whether `s` meets the paper's success test: the pelvis within the success distance of
    /// the lying spot, lying face up, head to feet along the bed.
    pub fn succeeded(&self, s: &Snapshot) -> bool {
        let c = &self.cfg.success;
        let Some((spot, bed_yaw)) = lying_spot(s, c.lie_offset) else { return false };
        let close = (spot - s.base.pos).xy().norm() < c.distance;
        let forward = s.base.rot * Vec3::x();
        let face_up = forward.z.clamp(-1.0, 1.0).acos() < c.face_up_deg.to_radians();
        let to_feet = (s.base.pos - s.links.head.pos).xy();
        let along = to_feet.norm() > 1e-3
            && wrap_angle(to_feet.y.atan2(to_feet.x) - bed_yaw).abs() < c.direction_deg.to_radians();
        close && face_up && along
    }
}

/// A bed placed relative to the robot as a random lieDown clip has it relative to its pelvis at
/// the clip's first frame; `None` without clips.
fn in_distribution_bed(
    motion: &Motion,
    cfg: &LieDownConfig,
    robot_pos: Vec3,
    robot_rot: &Quat,
    rng: &mut ChaCha8Rng,
) -> Option<BedPlacement> {
    let skill = motion.lie_skill?;
    let lib = motion.rsi.lib();
    let clips = &lib.skills().get(skill)?.clips;
    let clip = *clips.get(rng.random_range(0..clips.len().max(1)))?;
    let relation = ClipRelative::of_clip(lib, clip, 0.0, 0.0)?;
    let (point, yaw) = relation.place(robot_pos, robot_rot);
    Some(clip_bed(&cfg.scene, point, yaw, [robot_pos.x, robot_pos.y], rng))
}

impl TaskEnv for LieDownEnv {
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()> {
        self.bed = Some(self.placement.build(world)?);
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let bed = self.bed.ok_or_else(|| anyhow::anyhow!("lie_down: the bed was never built"))?;
        self.stage.reset();
        let robot = self.draw_start(world, rng)?;
        self.placement.apply(world, bed)?;
        world.write_robot_state(&robot)?;
        if self.reference_reset {
            // A lieDown clip state may start a few centimetres inside the bed with our shapes.
            let _ = world.lift_out_of_scene(MAX_START_LIFT_M);
        }
        Ok(())
    }

    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose> {
        bed_seat(s).map(|(point, yaw)| ObjectPose { pos: point, rot: yaw_quat(yaw) })
    }

    fn advance(&mut self, s: &Snapshot) {
        self.stage.advance(&self.cfg.stage, s);
    }

    fn stage(&self) -> u32 {
        self.stage.stage()
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        let t = &self.cfg.termination;
        let far = bed_seat(s).is_none_or(|(point, _)| (point - s.base.pos).norm() > t.tilt_beyond);
        t.limits.too_low(s).or_else(|| if far { t.limits.tilted(s) } else { None })
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        out[0] = bed_seat(s).map_or(0.0, |(point, _)| (point - s.base.pos).xy().norm());
        out[1] = self.stage.stage() as f32;
    }

    fn success(&self, s: &Snapshot) -> Option<bool> {
        Some(self.succeeded(s))
    }

    fn started_from_reference(&self) -> bool {
        self.reference_reset
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_bed;
    use crate::stage::LYING;
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;
    use std::f32::consts::PI;

    fn env() -> LieDownEnv {
        LieDownEnv::new(LieDownConfig::for_profile(Profile::Paper), ResetConfig::default(), None)
    }

    /// Lying face up on the bed of the clips' frame (point at the origin, 0.4 m, yaw π), the
    /// pelvis `offset` from the lying spot (0.2, 0), the whole body turned `turn_deg` about
    /// the vertical and tilted `tilt_deg` up from flat.
    fn lying(offset: Vec3, turn_deg: f32, tilt_deg: f32) -> Snapshot {
        let mut s = test_bed(resting_snapshot(), Vec3::new(0.0, 0.0, 0.4), PI);
        let flat = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
        let flat = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(flat));
        s.base.rot = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), turn_deg.to_radians())
            * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), -tilt_deg.to_radians())
            * flat;
        s.base.pos = Vec3::new(0.2, 0.0, 0.46) + offset;
        s.links.head.pos = s.base.pos + 0.45 * (s.base.rot * Vec3::z());
        s.stage = LYING;
        s
    }

    #[test]
    fn success_needs_the_spot_within_10_cm_face_up_and_the_body_along_the_bed() {
        let e = env();
        assert!(e.succeeded(&lying(Vec3::zeros(), 0.0, 0.0)));
        assert!(e.succeeded(&lying(Vec3::new(0.07, -0.06, 0.05), 14.0, 20.0)));
        assert!(!e.succeeded(&lying(Vec3::new(0.08, 0.07, 0.0), 0.0, 0.0)), "10.6 cm away");
        assert!(!e.succeeded(&lying(Vec3::zeros(), 16.0, 0.0)), "16° off the bed's axis");
        assert!(!e.succeeded(&lying(Vec3::zeros(), 180.0, 0.0)), "head at the other end");
        assert!(!e.succeeded(&lying(Vec3::zeros(), 0.0, 35.0)), "propped up 35°");
        // Standing upright on the spot: facing sideways, not up.
        let mut standing = lying(Vec3::zeros(), 0.0, 0.0);
        standing.base.rot = Quat::identity();
        standing.links.head.pos = standing.base.pos + Vec3::new(0.0, 0.0, 0.45);
        assert!(!e.succeeded(&standing));
        assert!(!e.succeeded(&resting_snapshot()), "no bed");
    }

    #[test]
    fn the_tilt_test_is_off_near_the_bed_and_the_height_test_always_on() {
        let e = env();
        let near = lying(Vec3::zeros(), 0.0, 0.0);
        assert_eq!(e.termination(&near), None, "lying is a large tilt, allowed at the bed");
        let mut far = near.clone();
        far.base.pos.x += 2.0;
        assert_eq!(e.termination(&far), Some("tilt"));
        let mut low = near.clone();
        low.base.pos.z = 0.24;
        assert_eq!(e.termination(&low), Some("pelvis_low"));
    }

    #[test]
    fn info_reports_the_bed_distance_and_the_stage() {
        let mut e = env();
        let s = test_bed(resting_snapshot(), Vec3::new(0.3, 0.4, 0.4), 0.0);
        e.advance(&s);
        let mut out = [9.0; 2];
        e.info(&s, &mut out);
        assert!((out[0] - 0.5).abs() < 1e-5 && out[1] == 0.0, "{out:?}");
    }
}
