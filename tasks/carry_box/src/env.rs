//! The per-environment part of carry_box: the box scene, hybrid RSI resets (default pose, loco,
//! pickUp, carryWith and putDown clip states, each with the scene the release gives it), the
//! pick-up stage, termination and the success tests.

use crate::config::CarryBoxConfig;
use crate::observation::ObservationFlag;
use crate::scene::{
    BOX, BoxScene, SceneIds, box_around_robot, draw_goal, draw_half_extents, goal, goal_height,
    goal_near_carried_box,
};
use physhsi_core::motion::features::ObjectPose;
use physhsi_core::motion::rsi::RsiState;
use physhsi_core::sim::{RobotStateWrite, World};
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::random::uniform;
use physhsi_core::task::reset::{ResetConfig, default_root, default_state, reference_state};
use physhsi_core::task::{Snapshot, TaskEnv, Termination};
use physhsi_math::{Vec3, heading, projected_gravity};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Info values carry_box reports every step: the horizontal pelvis–box distance, the 3-D
/// box–goal distance, how far the box rose above where it started, and whether the episode
/// picked the box up (latched; the evaluation reports its rate as the pick-up stage's success).
pub const INFO_NAMES: [&str; 4] = ["box_distance", "box_goal_distance", "box_lift", PICKED_UP];

/// The info value that flags the pick-up stage.
pub const PICKED_UP: &str = "picked_up";

/// A box written into the hands of a carrying pose is shrunk until the robot reaches no deeper
/// into it than this (m): our box sizes are not the clips', and rapier pushes a deep overlap apart
/// with a kick that blows the episode up (every carryWith start did before this fit).
const FIT_TOLERANCE_M: f32 = 0.005;
/// Shrink factors per fitting step, along the box's x (forward, toward the torso), y (between the
/// palms) and z.
const FIT_SHRINK: [f32; 3] = [0.92, 0.85, 0.95];
/// Fitting steps before the box is left as it is (the episode then starts with the overlap).
const MAX_FIT_STEPS: usize = 20;
/// The smallest half extent fitting shrinks a box to (m).
const MIN_FIT_HALF: f32 = 0.04;

/// The name of the pick-up contact key frame in the pickUp clips (the release's
/// `contact_index`).
const CONTACT_KEY_FRAME: &str = "contact";

/// The reference motions and how resets use them.
pub struct Motion {
    /// Reference-state resets (and the motion library they draw from).
    pub rsi: HybridRsi,
    /// Indices of the pickUp, carryWith and putDown skills in the library.
    pub pick_up: Option<usize>,
    /// See [`Motion::pick_up`].
    pub carry_with: Option<usize>,
    /// See [`Motion::pick_up`].
    pub put_down: Option<usize>,
}

/// One carry_box environment.
pub struct CarryBoxEnv {
    cfg: CarryBoxConfig,
    reset_cfg: ResetConfig,
    motion: Option<Arc<Motion>>,
    ids: Option<SceneIds>,
    scene: BoxScene,
    reference_reset: bool,
    start_box_z: f32,
    picked_up: bool,
}

impl CarryBoxEnv {
    /// An environment with `cfg`; `motion` enables reference-state resets.
    pub fn new(cfg: CarryBoxConfig, reset_cfg: ResetConfig, motion: Option<Arc<Motion>>) -> Self {
        let scene = BoxScene::initial();
        Self {
            cfg,
            reset_cfg,
            motion,
            ids: None,
            start_box_z: scene.box_pos.z,
            scene,
            reference_reset: false,
            picked_up: false,
        }
    }

    /// The scene of the running episode.
    pub fn scene(&self) -> &BoxScene {
        &self.scene
    }

    /// The robot state of this reset, with the scene it goes with in `self.scene`.
    fn draw_start(&mut self, world: &World, rng: &mut ChaCha8Rng) -> RobotStateWrite {
        let half = draw_half_extents(&self.cfg.scene.box_size, rng);
        let density = uniform(rng, self.cfg.scene.box_density);
        let motion = self.motion.clone();
        let drawn = motion.as_ref().and_then(|m| m.rsi.draw(rng).map(|d| (m, d)));
        self.reference_reset = drawn.is_some();
        match drawn {
            Some((m, d)) => {
                let robot = reference_state(world, &d.state, Vec3::zeros(), &self.reset_cfg, rng);
                let pelvis_xy = [robot.root_pos.x, robot.root_pos.y];
                self.scene = match clip_scene(&self.cfg, m, &d, half, density, pelvis_xy, rng) {
                    Some(scene) => scene,
                    None => self.random_scene(pelvis_xy, half, density, rng),
                };
                robot
            }
            None => {
                let (pos, rot) = default_root(world.config().default_root_height);
                self.scene = self.random_scene([pos.x, pos.y], half, density, rng);
                default_state(world, pos, rot, &self.reset_cfg, rng)
            }
        }
    }

    /// A default or loco start's scene: the box on its platform around the robot, raised by the
    /// settling drop, the goal by the configured rule.
    fn random_scene(&self, pelvis_xy: [f32; 2], half: Vec3, density: f32, rng: &mut ChaCha8Rng) -> BoxScene {
        let s = &self.cfg.scene;
        let (rest, box_yaw) = box_around_robot(s, pelvis_xy, &half, rng);
        let goal = draw_goal(s, &rest, pelvis_xy, &half, rng);
        BoxScene {
            box_pos: rest + Vec3::new(0.0, 0.0, s.settle_drop),
            box_yaw,
            half,
            density,
            start_platform: Some(rest - Vec3::new(0.0, 0.0, half.z)),
            goal,
        }
    }

    /// Shrinks a box that starts in the hands until the robot's colliders reach at most
    /// [`FIT_TOLERANCE_M`] into it; returns whether it fits.
    fn fit_box_to_the_hands(&mut self, world: &mut World, ids: &SceneIds) -> anyhow::Result<bool> {
        for _ in 0..MAX_FIT_STEPS {
            if world.object_penetration(ids.box_id)? <= FIT_TOLERANCE_M {
                return Ok(true);
            }
            let h = self.scene.half;
            self.scene.half = Vec3::new(h.x * FIT_SHRINK[0], h.y * FIT_SHRINK[1], h.z * FIT_SHRINK[2])
                .map(|v| v.max(MIN_FIT_HALF));
            self.scene.apply(world, ids, &self.cfg.scene)?;
        }
        Ok(world.object_penetration(ids.box_id)? <= FIT_TOLERANCE_M)
    }

    /// Whether `s` meets the paper's success test: the box within the success distance of the
    /// goal, upright.
    pub fn succeeded(&self, s: &Snapshot) -> bool {
        let c = &self.cfg.success;
        ObservationFlag { distance: c.distance, max_tilt: c.max_tilt }.placed(s)
    }

    /// Whether the episode has picked the box up (latched by [`TaskEnv::advance`]).
    pub fn picked_up(&self) -> bool {
        self.picked_up
    }
}

/// The scene after a pickUp, carryWith or putDown clip's sampled phase (spec §5.2), `None` for a
/// loco clip: the box where the clip has it (at least resting on the ground), turned to the
/// pelvis heading (half the time 180° more); before a pickUp's contact frame the start platform
/// under it where the clip touches it; the goal random (pickUp), near the carried box
/// (carryWith) or the clip's last box position (putDown).
fn clip_scene(
    cfg: &CarryBoxConfig,
    m: &Motion,
    d: &RsiState,
    half: Vec3,
    density: f32,
    pelvis_xy: [f32; 2],
    rng: &mut ChaCha8Rng,
) -> Option<BoxScene> {
    let skill = Some(d.skill);
    if skill != m.pick_up && skill != m.carry_with && skill != m.put_down {
        return None;
    }
    let clip_box = d.state.object?;
    let mut box_pos = clip_box.pos;
    box_pos.z = box_pos.z.max(half.z);
    let flip = if rng.random::<bool>() { std::f32::consts::PI } else { 0.0 };
    let box_yaw = heading(&d.state.root_rot) + flip;
    let lib = m.rsi.lib();
    let s = &cfg.scene;
    let (start_platform, goal) = if skill == m.pick_up {
        let c = &lib.lib_clip(d.state.clip).clip;
        let contact = c.key_frame(CONTACT_KEY_FRAME).map(|f| f as f32 / c.fps);
        let platform = contact.filter(|&t| d.state.time < t).and_then(|t| {
            let at = lib.state(d.state.clip, t, true).object?;
            Some(Vec3::new(at.pos.x, at.pos.y, box_pos.z - half.z))
        });
        (platform, draw_goal(s, &box_pos, pelvis_xy, &half, rng))
    } else if skill == m.carry_with {
        (None, goal_near_carried_box(s, &box_pos, &half, rng))
    } else {
        let last = lib.state(d.state.clip, lib.duration(d.state.clip), true).object?.pos;
        (None, Vec3::new(last.x, last.y, goal_height(s, last.z.min(box_pos.z), &half)))
    };
    Some(BoxScene { box_pos, box_yaw, half, density, start_platform, goal })
}

impl TaskEnv for CarryBoxEnv {
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()> {
        self.ids = Some(self.scene.build(world, &self.cfg.scene)?);
        Ok(())
    }

    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let ids = self.ids.ok_or_else(|| anyhow::anyhow!("carry_box: the scene was never built"))?;
        let robot = self.draw_start(world, rng);
        self.scene.apply(world, &ids, &self.cfg.scene)?;
        world.write_robot_state(&robot)?;
        if self.scene.start_platform.is_none() {
            self.fit_box_to_the_hands(world, &ids)?;
        }
        // A box on a platform rests half its height above the platform's top; one that starts in
        // the hands (no platform) counts as picked up already.
        self.start_box_z =
            self.scene.start_platform.map_or(self.scene.box_pos.z, |top| top.z + self.scene.half.z);
        self.picked_up = self.scene.start_platform.is_none();
        Ok(())
    }

    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose> {
        s.object(BOX).map(|b| ObjectPose { pos: b.pose.pos, rot: b.pose.rot })
    }

    fn advance(&mut self, s: &Snapshot) {
        let Some(b) = s.object(BOX) else { return };
        let hands = 0.5 * (s.links.left_palm.pos + s.links.right_palm.pos);
        let c = &self.cfg.success;
        if b.pose.pos.z - self.start_box_z > c.pick_lift && (hands - b.pose.pos).norm() < c.pick_hold_distance
        {
            self.picked_up = true;
        }
    }

    fn stage(&self) -> u32 {
        u32::from(self.picked_up)
    }

    fn termination(&self, s: &Snapshot) -> Option<Termination> {
        let t = &self.cfg.termination;
        if let Some(reason) = t.limits.check(s) {
            return Some(reason);
        }
        if s.links.head.pos.z < t.min_head_height {
            return Some("head_low");
        }
        let b = s.object(BOX)?;
        if b.lin_vel.xy().norm() > t.max_box_speed {
            return Some("box_fast");
        }
        (t.box_tilt && projected_gravity(&b.pose.rot).z > t.box_tilt_gravity_z).then_some("box_tipped")
    }

    fn info(&self, s: &Snapshot, out: &mut [f32]) {
        let b = s.object(BOX).map(|b| b.pose.pos);
        out[0] = b.map_or(0.0, |p| (p - s.base.pos).xy().norm());
        out[1] = match (b, goal(s)) {
            (Some(p), Some(g)) => (p - g).norm(),
            _ => 0.0,
        };
        out[2] = b.map_or(0.0, |p| p.z - self.start_box_z);
        out[3] = f32::from(u8::from(self.picked_up));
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
    use crate::scene::test_scene;
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_math::Quat;

    fn env() -> CarryBoxEnv {
        CarryBoxEnv::new(CarryBoxConfig::for_profile(Profile::Paper), ResetConfig::default(), None)
    }

    #[test]
    fn success_needs_the_box_within_10_cm_of_the_goal_and_upright() {
        let e = env();
        let goal = Vec3::new(1.0, 1.0, 0.4);
        assert!(e.succeeded(&test_scene(resting_snapshot(), Vec3::new(1.05, 1.0, 0.45), goal)));
        assert!(
            !e.succeeded(&test_scene(resting_snapshot(), Vec3::new(1.08, 1.0, 0.47), goal)),
            "10.6 cm away"
        );
        let mut tipped = test_scene(resting_snapshot(), Vec3::new(1.0, 1.0, 0.4), goal);
        tipped.objects[0].pose.rot = Quat::from_euler_angles(0.3, 0.0, 0.0);
        assert!(!e.succeeded(&tipped), "tilted 17°: gravity's horizontal part 0.30 > 0.2");
        tipped.objects[0].pose.rot = Quat::from_euler_angles(0.15, 0.0, 0.0);
        assert!(e.succeeded(&tipped), "tilted 8.6°: 0.15 < 0.2");
        assert!(!e.succeeded(&resting_snapshot()), "no box");
    }

    #[test]
    fn terminations_in_order_and_the_box_tilt_only_when_enabled() {
        let mut e = env();
        let s = test_scene(resting_snapshot(), Vec3::new(1.0, 0.0, 0.3), Vec3::new(2.0, 1.0, 0.4));
        assert_eq!(e.termination(&s), None);
        let mut pitched = s.clone();
        pitched.base.rot = Quat::from_euler_angles(0.0, 1.0, 0.0);
        assert_eq!(e.termination(&pitched), None, "pitch 1.0 is inside ±1.1");
        pitched.base.rot = Quat::from_euler_angles(0.0, -1.15, 0.0);
        assert_eq!(e.termination(&pitched), Some("tilt"));
        let mut low = s.clone();
        low.base.pos.z = 0.19;
        assert_eq!(e.termination(&low), Some("pelvis_low"));
        let mut head = s.clone();
        head.links.head.pos.z = 0.55;
        assert_eq!(e.termination(&head), Some("head_low"));
        let mut thrown = s.clone();
        thrown.objects[0].lin_vel = Vec3::new(2.5, 2.0, 0.0);
        assert_eq!(e.termination(&thrown), Some("box_fast"));
        let mut on_side = s.clone();
        on_side.objects[0].pose.rot = Quat::from_euler_angles(1.6, 0.0, 0.0);
        assert_eq!(e.termination(&on_side), None, "stage 1 lets the box tip");
        e.cfg.termination.box_tilt = true;
        assert_eq!(e.termination(&on_side), Some("box_tipped"));
        on_side.objects[0].pose.rot = Quat::from_euler_angles(1.4, 0.0, 0.0);
        assert_eq!(e.termination(&on_side), None, "80° is not tipped over (gravity z −0.17)");
    }

    #[test]
    fn the_pick_up_latches_once_the_box_is_lifted_in_the_hands() {
        let mut e = env();
        e.start_box_z = 0.3;
        let mut s = test_scene(resting_snapshot(), Vec3::new(0.3, 0.0, 0.35), Vec3::new(2.0, 1.0, 0.4));
        e.advance(&s);
        assert!(!e.picked_up(), "5 cm up is not lifted");
        s.objects[0].pose.pos = Vec3::new(0.3, 0.0, 0.95);
        e.advance(&s);
        assert!(e.picked_up(), "0.65 m up, 0.11 m from the palms");
        let mut out = [0.0; 4];
        s.objects[0].pose.pos = Vec3::new(2.0, 1.0, 0.2);
        e.advance(&s);
        e.info(&s, &mut out);
        assert_eq!(out[3], 1.0, "latched after the box was dropped");
        assert!((out[1] - 0.2).abs() < 1e-5 && (out[2] + 0.1).abs() < 1e-5, "{out:?}");
        // Knocked up into the air far from the hands: not a pick-up.
        let mut e = env();
        e.start_box_z = 0.3;
        s.objects[0].pose.pos = Vec3::new(1.5, 0.0, 0.9);
        e.advance(&s);
        assert!(!e.picked_up());
    }
}
