//! The per-environment part of sit_down: scene, hybrid RSI resets, termination and success.

use crate::config::SitDownConfig;
use crate::rewards::CHAIR;
use crate::scene::{ChairPlacement, random_chair, random_size};
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::sim::{ObjectId, World};
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::placement::{ClipRelative, platform_pose, platform_top};
use physhsi_core::task::kit::random::uniform;
use physhsi_core::task::reset::{ResetConfig, default_root, default_state, reference_state};
use physhsi_core::task::{SceneSet, Snapshot, TaskEnv, Termination};
use physhsi_math::{Quat, Vec3, heading, wrap_angle};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Info values sit_down reports every step (success and the start kind are reported per
/// episode through [`TaskEnv::success`] and [`TaskEnv::started_from_reference`]).
pub const INFO_NAMES: [&str; 1] = ["chair_distance"];

/// The reference motions and how resets use them.
pub struct Motion {
    /// Reference-state resets (and the motion library they draw from).
    pub rsi: HybridRsi,
    /// Index of the sitDown skill in the library.
    pub sit_skill: Option<usize>,
}

/// One sit_down environment.
pub struct SitDownEnv {
    cfg: SitDownConfig,
    reset_cfg: ResetConfig,
    motion: Option<Arc<Motion>>,
    chair: Option<ObjectId>,
    placement: ChairPlacement,
    reference_reset: bool,
    /// The sitDown clip this episode re-enacts and its start time.
    tracked: Option<(usize, f32)>,
}

impl SitDownEnv {
    /// An environment with `cfg`; `motion` enables reference-state resets.
    pub fn new(cfg: SitDownConfig, reset_cfg: ResetConfig, motion: Option<Arc<Motion>>) -> Self {
        let placement = ChairPlacement { seat: Vec3::new(2.0, 0.0, 0.45), yaw: 0.0, size: [0.4, 0.4] };
        Self { cfg, reset_cfg, motion, chair: None, placement, reference_reset: false, tracked: None }
    }

    fn place_chair(&mut self, world: &mut World) -> anyhow::Result<()> {
        let id = self.chair.ok_or_else(|| anyhow::anyhow!("sit_down: the chair was never built"))?;
        self.placement.apply(world, id, self.cfg.scene.thickness)
    }

    /// Whether `s` meets the paper's success test.
    pub fn succeeded(&self, s: &Snapshot) -> bool {
        let Some((seat, chair_yaw)) = seat_of(s) else { return false };
        let close = (s.links.pelvis_contact.pos - seat).norm() < self.cfg.success.distance;
        let aligned =
            wrap_angle(heading(&s.base.rot) - chair_yaw).abs() < self.cfg.success.heading_deg.to_radians();
        close && aligned
    }
}

/// A chair placed relative to the robot exactly as a random sitDown clip places it relative to
/// its pelvis at a phase drawn from `cfg.scene.clip_phase` (the first frame by default), no
/// closer than `min_distance` ([`ClipRelative`]), with the clip and the time it was taken at;
/// `None` without clips.
fn in_distribution_chair(
    motion: &Motion,
    cfg: &SitDownConfig,
    robot_pos: Vec3,
    robot_rot: &Quat,
    rng: &mut ChaCha8Rng,
) -> Option<(ChairPlacement, (usize, f32))> {
    let skill = motion.sit_skill?;
    let lib = motion.rsi.lib();
    let clips = &lib.skills().get(skill)?.clips;
    let clip = *clips.get(rng.random_range(0..clips.len().max(1)))?;
    let time = uniform(rng, cfg.scene.clip_phase).clamp(0.0, 1.0) * lib.duration(clip);
    let relation = ClipRelative::of_clip(lib, clip, time, cfg.scene.min_distance)?;
    let (seat, yaw) = relation.place(robot_pos, robot_rot);
    Some((ChairPlacement { seat, yaw, size: random_size(&cfg.scene, rng) }, (clip, relation.time)))
}

fn seat_of(s: &Snapshot) -> Option<(Vec3, f32)> {
    platform_top(s, CHAIR)
}

impl TaskEnv for SitDownEnv {
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()> {
        let t = self.cfg.scene.thickness;
        let p = self.placement;
        self.chair = Some(world.add_static_box(CHAIR, p.half_extents(t), p.box_centre(t), p.rotation())?);
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let motion = self.motion.clone();
        let drawn = motion.as_ref().and_then(|m| m.rsi.draw(rng));
        self.reference_reset = drawn.is_some();
        self.tracked = None;
        let robot = match (&motion, drawn) {
            (Some(m), Some(drawn)) => {
                let state = reference_state(world, &drawn.state, Vec3::zeros(), &self.reset_cfg, rng);
                let from_clip = (Some(drawn.skill) == m.sit_skill).then_some(drawn.state.object).flatten();
                self.placement = match from_clip {
                    // The scene after the sampled phase: the chair where the clip sits, and the
                    // episode re-enacts the clip from there.
                    Some(chair) => {
                        self.tracked = Some((drawn.state.clip, drawn.state.time));
                        ChairPlacement {
                            seat: chair.pos,
                            yaw: heading(&chair.rot),
                            size: random_size(&self.cfg.scene, rng),
                        }
                    }
                    None => random_chair(&self.cfg.scene, [state.root_pos.x, state.root_pos.y], rng),
                };
                state
            }
            _ => {
                let (pos, rot) = default_root(world.config().default_root_height);
                let from_data = match (self.cfg.scene.mode, &motion) {
                    (SceneSet::InDistribution, Some(m)) => {
                        in_distribution_chair(m, &self.cfg, pos, &rot, rng)
                    }
                    _ => None,
                };
                self.placement = match from_data {
                    Some((placement, tracked)) => {
                        self.tracked = Some(tracked);
                        placement
                    }
                    None => random_chair(&self.cfg.scene, [pos.x, pos.y], rng),
                };
                default_state(world, pos, rot, &self.reset_cfg, rng)
            }
        };
        world.write_robot_state(&robot)?;
        self.place_chair(world)
    }

    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose> {
        platform_pose(s, CHAIR)
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        self.cfg.termination.check(s)
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        out[0] = seat_of(s).map_or(0.0, |(seat, _)| (seat - s.base.pos).xy().norm());
    }

    fn success(&self, s: &Snapshot) -> Option<bool> {
        Some(self.succeeded(s))
    }

    fn started_from_reference(&self) -> bool {
        self.reference_reset
    }

    fn tracked_clip(&self) -> Option<(usize, f32)> {
        self.tracked
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_core::task::{ObjectSnapshot, Pose};

    /// A robot whose pelvis-contact point is `offset` from the centre of a 0.45 m seat facing
    /// +x, its heading `yaw_deg`.
    fn seated(offset: Vec3, yaw_deg: f32) -> Snapshot {
        let mut s = resting_snapshot();
        let seat = Vec3::new(1.0, 0.5, 0.45);
        let half = Vec3::new(0.2, 0.2, 0.01);
        s.objects.push(ObjectSnapshot {
            name: CHAIR.into(),
            pose: Pose::new(seat - Vec3::new(0.0, 0.0, half.z), Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: half,
            enabled: true,
        });
        s.base.rot = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw_deg.to_radians());
        s.links.pelvis_contact.pos = seat + offset;
        s.base.pos = s.links.pelvis_contact.pos + Vec3::new(0.0, 0.0, 0.15);
        s
    }

    fn env() -> SitDownEnv {
        SitDownEnv::new(SitDownConfig::for_profile(Profile::Paper), ResetConfig::default(), None)
    }

    /// The paper's test: base (here the seat-level pelvis-contact point) within 0.1 m of the
    /// target and the heading within 15° of the chair's.
    #[test]
    fn success_needs_the_seat_within_10_cm_and_the_heading_within_15_degrees() {
        let e = env();
        assert_eq!(e.success(&seated(Vec3::new(0.05, -0.05, 0.02), 10.0)), Some(true));
        assert_eq!(e.success(&seated(Vec3::new(0.09, 0.0, 0.0), -14.0)), Some(true));
        assert_eq!(e.success(&seated(Vec3::new(0.08, 0.0, 0.07), 0.0)), Some(false), "10.6 cm away");
        assert_eq!(e.success(&seated(Vec3::zeros(), 16.0)), Some(false), "16° off");
        assert_eq!(e.success(&seated(Vec3::zeros(), 180.0)), Some(false), "facing the chair's back");
        // A standing robot next to the chair: the contact point is 0.3 m above the seat.
        assert_eq!(e.success(&seated(Vec3::new(0.0, 0.0, 0.3), 0.0)), Some(false));
        // No chair in the scene: not a success.
        assert_eq!(e.success(&resting_snapshot()), Some(false));
    }
}
