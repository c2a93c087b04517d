//! Where a task puts its object at a reset: anywhere around the robot facing it (the paper's
//! scene randomization), or where a reference clip puts it relative to its pelvis (the paper's
//! in-distribution scenes); the thin platforms (seats, beds) such objects are.

use super::random::{Range, uniform};
use crate::task::Snapshot;
use physhsi_math::{Quat, Vec3, heading, heading_quat};
use physhsi_motion::features::ObjectPose;
use physhsi_motion::library::MotionLib;
use physhsi_motion::objects::yaw_quat;
use physhsi_sim::{ObjectId, World};
use rand::Rng;

/// A thin static platform (a chair seat, a bed top): top-surface centre, heading, size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformPlacement {
    /// Centre of the top surface (world).
    pub seat: Vec3,
    /// Heading of the platform's +x axis (the direction a seated robot faces).
    pub yaw: f32,
    /// Length (x) and width (y).
    pub size: [f32; 2],
}

impl PlatformPlacement {
    /// Half extents of the platform box.
    pub fn half_extents(&self, thickness: f32) -> Vec3 {
        Vec3::new(0.5 * self.size[0], 0.5 * self.size[1], 0.5 * thickness)
    }

    /// Centre of the platform box (half a thickness below the top surface).
    pub fn box_centre(&self, thickness: f32) -> Vec3 {
        self.seat - Vec3::new(0.0, 0.0, 0.5 * thickness)
    }

    /// Orientation of the platform.
    pub fn rotation(&self) -> Quat {
        yaw_quat(self.yaw)
    }

    /// Moves the platform object `id` of `world` here, `thickness` thick.
    pub fn apply(&self, world: &mut World, id: ObjectId, thickness: f32) -> anyhow::Result<()> {
        world.set_object_half_extents(id, self.half_extents(thickness))?;
        let zero = Vec3::zeros();
        world.set_object_pose(id, self.box_centre(thickness), self.rotation(), zero, zero)?;
        Ok(())
    }
}

/// The top-surface centre and heading of the box object `name` in `s` (a chair's seat point,
/// a bed's lying surface), `None` when the scene has none.
pub fn platform_top(s: &Snapshot, name: &str) -> Option<(Vec3, f32)> {
    let c = s.object(name)?;
    let top = c.pose.pos + c.pose.rot.transform_vector(&Vec3::new(0.0, 0.0, c.half_extents.z));
    Some((top, heading(&c.pose.rot)))
}

/// The pose the discriminator features read for the platform `name` of `s`: its top-surface
/// centre with a heading-only rotation ([`crate::task::TaskEnv::amp_object`] of the chair and
/// bed tasks).
pub fn platform_pose(s: &Snapshot, name: &str) -> Option<ObjectPose> {
    let (top, yaw) = platform_top(s, name)?;
    Some(ObjectPose { pos: top, rot: yaw_quat(yaw) })
}

/// Anywhere in the task space around the pelvis, roughly facing the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AroundRobot {
    /// Offset from the pelvis along x and along y, each U(lo, hi).
    pub offset: Range,
    /// Minimum horizontal pelvis–object distance; closer draws are redrawn.
    pub min_distance: f32,
    /// The object's +x faces the robot within ± this angle (rad).
    pub yaw_spread: f32,
}

impl AroundRobot {
    /// Checks that the draw can end: a draw closer than `min_distance` is redrawn, so the offset
    /// square must reach farther. `min_key` and `offset_key` are the config keys named in the
    /// error.
    pub fn check_reachable(&self, min_key: &str, offset_key: &str) -> anyhow::Result<()> {
        let reach = self.offset[0].abs().max(self.offset[1].abs()) * std::f32::consts::SQRT_2;
        if reach <= self.min_distance {
            anyhow::bail!(
                "{min_key} = {} is beyond every point {offset_key} = {:?} can place",
                self.min_distance,
                self.offset
            );
        }
        Ok(())
    }

    /// Draws the object's horizontal offset from `pelvis_xy` and its heading.
    pub fn draw(&self, rng: &mut impl Rng) -> (f32, f32, f32) {
        let (dx, dy) = loop {
            let (dx, dy) = (uniform(rng, self.offset), uniform(rng, self.offset));
            if dx.hypot(dy) >= self.min_distance {
                break (dx, dy);
            }
        };
        let toward_robot = (-dy).atan2(-dx);
        (dx, dy, toward_robot + uniform(rng, [-self.yaw_spread, self.yaw_spread]))
    }
}

/// An object pose relative to a clip's pelvis: position in the pelvis heading frame, heading
/// relative to the pelvis heading, and the object's height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRelative {
    /// Object position minus pelvis position, in the pelvis heading frame (z included).
    pub offset: Vec3,
    /// Object heading minus pelvis heading.
    pub yaw: f32,
    /// The object's world height in the clip.
    pub height: f32,
    /// The clip time (s) the relation was taken at.
    pub time: f32,
}

/// How far back in the clip [`clip_relative`] steps while the object is too close.
pub const PHASE_STEP_S: f32 = 0.05;

impl ClipRelative {
    /// Where clip `clip` has its object relative to its pelvis at `time` s, stepped back in
    /// [`PHASE_STEP_S`] steps to the latest instant at which the object is at least
    /// `min_distance` away horizontally (or the clip's start); `None` for a clip without one.
    pub fn of_clip(lib: &MotionLib, clip: usize, time: f32, min_distance: f32) -> Option<Self> {
        let mut time = time.clamp(0.0, lib.duration(clip));
        loop {
            let at = lib.state(clip, time, true);
            let object = at.object?;
            let offset = heading_quat(&at.root_rot).inverse_transform_vector(&(object.pos - at.root_pos));
            if offset.xy().norm() >= min_distance || time <= 0.0 {
                let yaw = heading(&object.rot) - heading(&at.root_rot);
                return Some(Self { offset, yaw, height: object.pos.z, time });
            }
            time = (time - PHASE_STEP_S).max(0.0);
        }
    }

    /// The same relation applied to a robot at `pos` with orientation `rot`: the object's world
    /// position (at its clip height) and heading.
    pub fn place(&self, pos: Vec3, rot: &Quat) -> (Vec3, f32) {
        let xy = pos + heading_quat(rot).transform_vector(&self.offset);
        (Vec3::new(xy.x, xy.y, self.height), heading(rot) + self.yaw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_math::wrap_angle;
    use proptest::prelude::*;
    use rand::SeedableRng;

    #[test]
    fn the_box_top_is_the_seat_and_reads_back_from_a_snapshot() {
        let c = PlatformPlacement { seat: Vec3::new(0.5, 0.2, 0.45), yaw: 0.7, size: [0.4, 0.5] };
        let top = c.box_centre(0.02).z + c.half_extents(0.02).z;
        assert!((top - 0.45).abs() < 1e-6);
        let mut s = crate::task::test_support::resting_snapshot();
        s.objects.push(crate::task::ObjectSnapshot {
            name: "chair".into(),
            pose: crate::task::Pose::new(c.box_centre(0.02), c.rotation()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: c.half_extents(0.02),
            enabled: true,
        });
        let (seat, yaw) = platform_top(&s, "chair").expect("a chair");
        assert!((seat - c.seat).norm() < 1e-6 && (yaw - 0.7).abs() < 1e-6);
        assert!(platform_top(&s, "bed").is_none());
    }

    proptest! {
        /// Draws respect the offset range and the minimum distance, and the object faces the
        /// robot within the spread.
        #[test]
        fn draws_respect_the_ranges_and_face_the_robot(seed in 0u64..1000, spread in 0.0f32..1.5) {
            let cfg = AroundRobot { offset: [-5.0, 5.0], min_distance: 0.5, yaw_spread: spread };
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let (dx, dy, yaw) = cfg.draw(&mut rng);
            prop_assert!((-5.0..=5.0).contains(&dx) && (-5.0..=5.0).contains(&dy));
            prop_assert!(dx.hypot(dy) >= 0.5);
            prop_assert!(wrap_angle(yaw - (-dy).atan2(-dx)).abs() <= spread + 1e-5);
        }

        /// Placing a clip relation on a robot keeps the object's distance and relative heading.
        #[test]
        fn placing_a_relation_keeps_distance_and_relative_heading(
            x in -3.0f32..3.0, y in -3.0f32..3.0, robot_yaw in -3.0f32..3.0, rel_yaw in -3.0f32..3.0,
        ) {
            let rel =
                ClipRelative { offset: Vec3::new(0.8, -0.3, 0.4), yaw: rel_yaw, height: 0.45, time: 0.0 };
            let rot = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), robot_yaw);
            let (pos, yaw) = rel.place(Vec3::new(x, y, 0.8), &rot);
            prop_assert!(((pos - Vec3::new(x, y, 0.0)).xy().norm() - 0.8f32.hypot(0.3)).abs() < 1e-4);
            prop_assert!((pos.z - 0.45).abs() < 1e-6);
            prop_assert!(wrap_angle(yaw - robot_yaw - rel_yaw).abs() < 1e-5);
        }
    }
}
