//! The carry_box scene: a dynamic box, the start platform under it, the target platform under the
//! goal, and the goal itself (a hidden marker at the desired box centre), and where they go at a
//! reset (paper appendix "Scene Randomization"; spec §5.2, §6.1).

use crate::config::{BoxSize, GoalRule, SceneConfig};
use physhsi_core::motion::objects::yaw_quat;
use physhsi_core::sim::{ObjectId, World};
use physhsi_core::task::Snapshot;
use physhsi_core::task::kit::random::uniform;
use physhsi_math::{Vec3, projected_gravity};
use rand::Rng;

/// Name of the carried box.
pub const BOX: &str = "box";
/// Name of the platform the box starts on.
pub const START_PLATFORM: &str = "platform";
/// Name of the platform under the goal.
pub const TARGET_PLATFORM: &str = "target_platform";
/// Name of the goal marker: the desired box centre (visual only, it never collides).
pub const GOAL: &str = "goal";

/// Where a hidden platform waits (the release spawns them at z = −5).
const HIDDEN_Z: f32 = -5.0;
/// Half edge of the goal marker.
const MARKER_HALF: f32 = 0.05;
/// Draws after which a placement that keeps its distance is given up for the last draw.
const MAX_DRAWS: usize = 1000;

/// One episode's scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxScene {
    /// Box centre (world).
    pub box_pos: Vec3,
    /// Heading of the box.
    pub box_yaw: f32,
    /// Half extents of the box.
    pub half: Vec3,
    /// Box density (kg/m³).
    pub density: f32,
    /// Top-surface centre of the start platform, `None` when it is hidden (the box starts in
    /// the hands, or past the pick-up contact of a clip).
    pub start_platform: Option<Vec3>,
    /// The goal: the desired box centre (world).
    pub goal: Vec3,
}

/// The scene objects of one world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneIds {
    /// The box.
    pub box_id: ObjectId,
    start: ObjectId,
    target: ObjectId,
    goal: ObjectId,
}

impl BoxScene {
    /// A scene for building the world: a 0.3 × 0.3 × 0.25 m box 2 m ahead on the ground.
    pub fn initial() -> Self {
        let half = Vec3::new(0.15, 0.15, 0.125);
        Self {
            box_pos: Vec3::new(2.0, 0.0, half.z),
            box_yaw: 0.0,
            half,
            density: 50.0,
            start_platform: None,
            goal: Vec3::new(3.0, 1.0, half.z + 0.02),
        }
    }

    /// Top-surface centre of the target platform: half a box below the goal.
    pub fn target_platform_top(&self) -> Vec3 {
        self.goal - Vec3::new(0.0, 0.0, self.half.z)
    }

    /// Adds the box, the two platforms and the goal marker to `world`, in that order.
    pub fn build(&self, world: &mut World, cfg: &SceneConfig) -> anyhow::Result<SceneIds> {
        let rot = yaw_quat(self.box_yaw);
        let box_id = world.add_dynamic_box(BOX, self.half, self.density, self.box_pos, rot)?;
        let platform = platform_half(cfg);
        let hidden = Vec3::new(0.0, 0.0, HIDDEN_Z);
        let start = world.add_static_box(START_PLATFORM, platform, hidden, rot)?;
        let target = world.add_static_box(TARGET_PLATFORM, platform, hidden, rot)?;
        let goal = world.add_static_box(GOAL, Vec3::repeat(MARKER_HALF), self.goal, rot)?;
        world.set_object_enabled(goal, false)?;
        let ids = SceneIds { box_id, start, target, goal };
        self.apply(world, &ids, cfg)?;
        Ok(ids)
    }

    /// Moves the scene objects `ids` of `world` here (the box at rest).
    pub fn apply(&self, world: &mut World, ids: &SceneIds, cfg: &SceneConfig) -> anyhow::Result<()> {
        let zero = Vec3::zeros();
        let rot = yaw_quat(self.box_yaw);
        world.set_object_half_extents(ids.box_id, self.half)?;
        world.set_object_density(ids.box_id, self.density)?;
        world.set_object_pose(ids.box_id, self.box_pos, rot, zero, zero)?;
        let below = Vec3::new(0.0, 0.0, 0.5 * cfg.platform_thickness);
        match self.start_platform {
            Some(top) => {
                world.set_object_enabled(ids.start, true)?;
                world.set_object_pose(ids.start, top - below, rot, zero, zero)?;
            }
            None => {
                world.set_object_pose(ids.start, Vec3::new(0.0, 0.0, HIDDEN_Z), rot, zero, zero)?;
                world.set_object_enabled(ids.start, false)?;
            }
        }
        world.set_object_pose(ids.target, self.target_platform_top() - below, rot, zero, zero)?;
        world.set_object_pose(ids.goal, self.goal, rot, zero, zero)?;
        Ok(())
    }
}

fn top_xy(p: Vec3) -> Vec3 {
    Vec3::new(p.x, p.y, 0.0)
}

/// Half extents of a platform.
fn platform_half(cfg: &SceneConfig) -> Vec3 {
    Vec3::new(0.5 * cfg.platform_size[0], 0.5 * cfg.platform_size[1], 0.5 * cfg.platform_thickness)
}

/// Draws the box's half extents.
pub fn draw_half_extents(size: &BoxSize, rng: &mut impl Rng) -> Vec3 {
    match size {
        BoxSize::Uniform { width, height } => {
            Vec3::new(uniform(rng, *width), uniform(rng, *width), uniform(rng, *height)) / 2.0
        }
        BoxSize::Grid { base, xy_scale, z_scale, step } => {
            let mut grid = |r: [f32; 2]| {
                let n = ((r[1] - r[0]) / step + 1e-3).floor() as usize + 1;
                r[0] + *step * rng.random_range(0..n) as f32
            };
            let (sx, sy, sz) = (grid(*xy_scale), grid(*xy_scale), grid(*z_scale));
            Vec3::new(base[0] * sx, base[1] * sy, base[2] * sz) / 2.0
        }
    }
}

/// U(lo, hi) with a random sign.
fn signed(rng: &mut impl Rng, range: [f32; 2]) -> f32 {
    let v = uniform(rng, range);
    if rng.random::<bool>() { v } else { -v }
}

/// The box centre and heading of a default or loco start: offset from the pelvis by ±U(lo, hi)
/// per axis (redrawn while nearer than the minimum distance), its centre U(height) but at least
/// half its height up, any heading.
pub fn box_around_robot(
    cfg: &SceneConfig,
    pelvis_xy: [f32; 2],
    half: &Vec3,
    rng: &mut impl Rng,
) -> (Vec3, f32) {
    let (mut dx, mut dy) = (signed(rng, cfg.box_offset), signed(rng, cfg.box_offset));
    for _ in 0..MAX_DRAWS {
        if dx.hypot(dy) >= cfg.box_min_distance {
            break;
        }
        (dx, dy) = (signed(rng, cfg.box_offset), signed(rng, cfg.box_offset));
    }
    let z = uniform(rng, cfg.box_height).max(half.z);
    let yaw = rng.random_range(0.0..std::f32::consts::TAU);
    (Vec3::new(pelvis_xy[0] + dx, pelvis_xy[1] + dy, z), yaw)
}

/// The goal for a box at `box_pos` and a robot at `pelvis_xy`, by the configured rule; its
/// centre U(goal_height) but at least half a box plus a platform thickness up.
pub fn draw_goal(
    cfg: &SceneConfig,
    box_pos: &Vec3,
    pelvis_xy: [f32; 2],
    half: &Vec3,
    rng: &mut impl Rng,
) -> Vec3 {
    let xy = match &cfg.goal {
        GoalRule::AroundRobot { offset, min_box_distance } => {
            let mut draw =
                || Vec3::new(pelvis_xy[0] + uniform(rng, *offset), pelvis_xy[1] + uniform(rng, *offset), 0.0);
            let mut g = draw();
            for _ in 0..MAX_DRAWS {
                if (g - top_xy(*box_pos)).norm() >= *min_box_distance {
                    break;
                }
                g = draw();
            }
            g
        }
        GoalRule::NearBox { distance, angle_deg } => {
            let toward_robot = (pelvis_xy[1] - box_pos.y).atan2(pelvis_xy[0] - box_pos.x);
            let angle = toward_robot + signed(rng, [angle_deg[0].to_radians(), angle_deg[1].to_radians()]);
            let d = uniform(rng, *distance);
            Vec3::new(box_pos.x + d * angle.cos(), box_pos.y + d * angle.sin(), 0.0)
        }
    };
    Vec3::new(xy.x, xy.y, goal_height(cfg, uniform(rng, cfg.goal_height), half))
}

/// A goal centre height raised to at least half a box plus a platform thickness.
pub fn goal_height(cfg: &SceneConfig, z: f32, half: &Vec3) -> f32 {
    z.max(half.z + cfg.platform_thickness)
}

/// The carryWith start's goal (spec §5.2): ±U(0.5, 4.0) per axis from the box.
pub fn goal_near_carried_box(cfg: &SceneConfig, box_pos: &Vec3, half: &Vec3, rng: &mut impl Rng) -> Vec3 {
    let (dx, dy) = (signed(rng, CARRY_GOAL_OFFSET), signed(rng, CARRY_GOAL_OFFSET));
    Vec3::new(box_pos.x + dx, box_pos.y + dy, goal_height(cfg, uniform(rng, cfg.goal_height), half))
}

/// The release's per-axis goal offset of a carryWith start (spec §5.2).
const CARRY_GOAL_OFFSET: [f32; 2] = [0.5, 4.0];

/// The box's state in `s`: centre and whether it is upright within `max_tilt` (the horizontal
/// part of gravity in the box frame).
pub fn box_upright(s: &Snapshot, max_tilt: f32) -> Option<(Vec3, bool)> {
    let b = s.object(BOX)?;
    Some((b.pose.pos, projected_gravity(&b.pose.rot).xy().norm() < max_tilt))
}

/// The goal (desired box centre) in `s`.
pub fn goal(s: &Snapshot) -> Option<Vec3> {
    s.object(GOAL).map(|g| g.pose.pos)
}

/// `s` with a 0.3 × 0.3 × 0.25 m box at `box_pos` on its start platform, and the goal at `goal`
/// over the target platform, everything unrotated.
#[cfg(test)]
pub(crate) fn test_scene(mut s: Snapshot, box_pos: Vec3, goal: Vec3) -> Snapshot {
    use physhsi_core::task::{ObjectSnapshot, Pose};
    let half = Vec3::new(0.15, 0.15, 0.125);
    let object = |name: &str, pos: Vec3, half: Vec3, enabled: bool| ObjectSnapshot {
        name: name.into(),
        pose: Pose::new(pos, physhsi_math::Quat::identity()),
        lin_vel: Vec3::zeros(),
        ang_vel: Vec3::zeros(),
        half_extents: half,
        enabled,
    };
    let platform = Vec3::new(0.2, 0.2, 0.01);
    let below = Vec3::new(0.0, 0.0, half.z + platform.z);
    s.objects.push(object(BOX, box_pos, half, true));
    s.objects.push(object(START_PLATFORM, box_pos - below, platform, true));
    s.objects.push(object(TARGET_PLATFORM, goal - below, platform, true));
    s.objects.push(object(GOAL, goal, Vec3::repeat(MARKER_HALF), false));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::CarryBoxConfig;
    use physhsi_core::Profile;
    use proptest::prelude::*;
    use rand::SeedableRng;

    #[test]
    fn the_release_grid_has_eight_xy_and_nine_z_scales() {
        let cfg = SceneConfig::official();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (mut xs, mut zs) = (std::collections::BTreeSet::new(), std::collections::BTreeSet::new());
        for _ in 0..4000 {
            let h = draw_half_extents(&cfg.box_size, &mut rng);
            xs.insert((h.x * 2000.0).round() as i32);
            zs.insert((h.z * 2000.0).round() as i32);
        }
        // 0.21 … 0.42 m and 0.15 … 0.35 m (spec §6.1).
        assert_eq!(xs.len(), 8, "{xs:?}");
        assert_eq!(zs.len(), 9, "{zs:?}");
        assert_eq!((xs.first(), xs.last()), (Some(&210), Some(&420)));
        assert_eq!((zs.first(), zs.last()), (Some(&150), Some(&350)));
    }

    proptest! {
        /// Boxes keep their distance from the robot and lie in the height range (at least
        /// resting on the ground); goals keep theirs from the box, above a platform.
        #[test]
        fn boxes_and_goals_respect_their_ranges(seed in 0u64..5000, x in -3.0f32..3.0, y in -3.0f32..3.0) {
            for profile in [Profile::Paper, Profile::Official] {
                let cfg = CarryBoxConfig::for_profile(profile).scene;
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                let half = draw_half_extents(&cfg.box_size, &mut rng);
                prop_assert!(half.x >= 0.1 - 1e-5 && half.x <= 0.25 + 1e-5 && half.z >= 0.075 - 1e-5 && half.z <= 0.175 + 1e-5);
                let (b, _) = box_around_robot(&cfg, [x, y], &half, &mut rng);
                let (dx, dy) = (b.x - x, b.y - y);
                prop_assert!(dx.hypot(dy) >= cfg.box_min_distance - 1e-4);
                prop_assert!(dx.abs() >= cfg.box_offset[0] - 1e-4 && dx.abs() <= cfg.box_offset[1] + 1e-4);
                prop_assert!(b.z >= half.z - 1e-6 && b.z <= cfg.box_height[1].max(half.z) + 1e-6);
                let g = draw_goal(&cfg, &b, [x, y], &half, &mut rng);
                prop_assert!(g.z >= half.z + cfg.platform_thickness - 1e-6);
                let d = (g - b).xy().norm();
                match cfg.goal {
                    GoalRule::NearBox { distance, .. } => prop_assert!(d >= distance[0] - 1e-4 && d <= distance[1] + 1e-4),
                    GoalRule::AroundRobot { min_box_distance, .. } => prop_assert!(d >= min_box_distance - 1e-4),
                }
            }
        }
    }

    /// The release's goal is on the robot's side of the box, 10°–80° off the box→robot line.
    #[test]
    fn release_goals_lie_on_the_robots_side_of_the_box() {
        let cfg = SceneConfig::official();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let half = Vec3::new(0.15, 0.15, 0.125);
        let b = Vec3::new(2.0, 0.0, 0.3);
        for _ in 0..500 {
            let g = draw_goal(&cfg, &b, [0.0, 0.0], &half, &mut rng);
            let to_goal = (g - b).xy();
            let angle = physhsi_math::wrap_angle(to_goal.y.atan2(to_goal.x) - std::f32::consts::PI).abs();
            assert!((10f32.to_radians() - 1e-4..=80f32.to_radians() + 1e-4).contains(&angle), "{angle}");
        }
    }
}
