//! The stand_up scene at a reset: the chair (a thin static platform), the seated starts on it
//! (default pose or a stable sitting pose) and the goal marker.

use crate::config::{SceneConfig, TargetPlacement};
use physhsi_core::motion::objects::yaw_quat;
use physhsi_core::motion::rsi::StablePose;
use physhsi_core::sim::RobotStateWrite;
use physhsi_core::task::NUM_JOINTS;
use physhsi_core::task::kit::placement::{AroundRobot, PlatformPlacement};
use physhsi_core::task::kit::random::uniform;
use physhsi_math::{Quat, Vec3, heading, quat_from_xyzw};
use rand::Rng;

/// Half the thickness of the release's stand-up platform (0.01 m): a stable pose's stored
/// chair position is the platform's centre, its seat surface this much higher.
const RELEASE_HALF_THICKNESS: f32 = 0.005;

fn random_size(cfg: &SceneConfig, rng: &mut impl Rng) -> [f32; 2] {
    [uniform(rng, cfg.length), uniform(rng, cfg.width)]
}

/// A chair for a default start: seat centre above the origin at a drawn height, heading and size
/// drawn from `cfg`.
pub fn default_chair(cfg: &SceneConfig, rng: &mut impl Rng) -> PlatformPlacement {
    let height = uniform(rng, cfg.height);
    PlatformPlacement {
        seat: Vec3::new(0.0, 0.0, height),
        yaw: uniform(rng, cfg.yaw),
        size: random_size(cfg, rng),
    }
}

/// Where the pelvis of a default start goes on `chair`: above the seat centre by
/// `cfg.pelvis_above_seat`, facing the chair's heading (release, spec §5.4).
pub fn seated_root(cfg: &SceneConfig, chair: &PlatformPlacement) -> (Vec3, Quat) {
    (chair.seat + Vec3::new(0.0, 0.0, cfg.pelvis_above_seat), yaw_quat(chair.yaw))
}

/// A stable sitting pose placed with its chair's seat centre above the origin and the chair
/// turned to a heading drawn from `cfg.yaw` (the whole seated scene turns with it: robot pose and
/// its stored velocities), the seat size drawn from `cfg` and the seat height the pose was
/// recorded on. The stored joint and root velocities are kept, as the release does.
pub fn stable_start(
    cfg: &SceneConfig,
    pose: &StablePose,
    rng: &mut impl Rng,
) -> (RobotStateWrite, PlatformPlacement) {
    let c = &pose.chair_state;
    let chair_centre = Vec3::new(c[0], c[1], c[2]);
    let stored_yaw = heading(&quat_from_xyzw([c[3], c[4], c[5], c[6]]));
    let yaw = uniform(rng, cfg.yaw);
    let turn = yaw_quat(yaw - stored_yaw);
    let r = &pose.root_state;
    let root = Vec3::new(r[0], r[1], r[2]);
    let offset = turn * Vec3::new(root.x - chair_centre.x, root.y - chair_centre.y, 0.0);
    let mut q = [0.0; NUM_JOINTS];
    q.copy_from_slice(&pose.joint_pos);
    let mut qd = [0.0; NUM_JOINTS];
    qd.copy_from_slice(&pose.joint_vel);
    let robot = RobotStateWrite {
        root_pos: Vec3::new(offset.x, offset.y, root.z),
        root_rot: turn * quat_from_xyzw([r[3], r[4], r[5], r[6]]),
        lin_vel: turn * Vec3::new(r[7], r[8], r[9]),
        ang_vel: turn * Vec3::new(r[10], r[11], r[12]),
        q,
        qd,
    };
    let seat = Vec3::new(0.0, 0.0, chair_centre.z + RELEASE_HALF_THICKNESS);
    (robot, PlatformPlacement { seat, yaw, size: random_size(cfg, rng) })
}

/// The chair of a loco reference start: around the robot at `robot_xy`, at least
/// `cfg.loco_chair_min_distance` away, any heading, at a drawn height.
pub fn loco_chair(cfg: &SceneConfig, robot_xy: [f32; 2], rng: &mut impl Rng) -> PlatformPlacement {
    let around = AroundRobot {
        offset: cfg.loco_chair_offset,
        min_distance: cfg.loco_chair_min_distance,
        yaw_spread: std::f32::consts::PI,
    };
    let (dx, dy, yaw) = around.draw(rng);
    PlatformPlacement {
        seat: Vec3::new(robot_xy[0] + dx, robot_xy[1] + dy, uniform(rng, cfg.height)),
        yaw,
        size: random_size(cfg, rng),
    }
}

/// The goal marker for a robot starting at `base` with heading `yaw`.
pub fn target(cfg: &SceneConfig, base: Vec3, yaw: f32, rng: &mut impl Rng) -> Vec3 {
    let (dx, dy) = match &cfg.target {
        TargetPlacement::Square { offset, min_distance } => {
            let around = AroundRobot { offset: *offset, min_distance: *min_distance, yaw_spread: 0.0 };
            let (dx, dy, _) = around.draw(rng);
            (dx, dy)
        }
        TargetPlacement::Ahead { distance, spread } => {
            let d = uniform(rng, *distance);
            let angle = yaw + uniform(rng, [-*spread, *spread]);
            (d * angle.cos(), d * angle.sin())
        }
    };
    Vec3::new(base.x + dx, base.y + dy, uniform(rng, cfg.target_height))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::StandUpConfig;
    use physhsi_core::Profile;
    use physhsi_math::wrap_angle;
    use proptest::prelude::*;
    use rand::SeedableRng;

    fn pose(chair_yaw: f32) -> StablePose {
        let cq = physhsi_math::quat_to_xyzw(&yaw_quat(chair_yaw));
        let rq = physhsi_math::quat_to_xyzw(&yaw_quat(chair_yaw + 0.1));
        StablePose {
            root_state: [1.1, 0.3, 0.6, rq[0], rq[1], rq[2], rq[3], 0.2, 0.0, 0.0, 0.0, 0.0, 0.5],
            joint_pos: vec![0.1; NUM_JOINTS],
            joint_vel: vec![0.0; NUM_JOINTS],
            chair_state: [1.0, 0.05, 0.45, cq[0], cq[1], cq[2], cq[3], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    proptest! {
        /// Turning a stable pose to a new chair heading keeps the pelvis's distance from the
        /// seat, its height, its heading relative to the chair and its speed.
        #[test]
        fn a_turned_stable_pose_keeps_its_relation_to_the_chair(seed in 0u64..500) {
            let cfg = StandUpConfig::for_profile(Profile::Paper).scene;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let p = pose(-std::f32::consts::FRAC_PI_2);
            let (robot, chair) = stable_start(&cfg, &p, &mut rng);
            prop_assert!((robot.root_pos.xy().norm() - 0.1f32.hypot(0.25)).abs() < 1e-5);
            prop_assert!((robot.root_pos.z - 0.6).abs() < 1e-6);
            prop_assert!((chair.seat - Vec3::new(0.0, 0.0, 0.455)).norm() < 1e-6);
            prop_assert!(wrap_angle(heading(&robot.root_rot) - chair.yaw - 0.1).abs() < 1e-4);
            prop_assert!((robot.lin_vel.norm() - 0.2).abs() < 1e-5 && (robot.ang_vel.z - 0.5).abs() < 1e-5);
        }

        /// The release's goal is 4–6 m away within ±90° of the heading; the paper's within the
        /// square, at least the minimum distance away.
        #[test]
        fn goals_respect_their_placement(seed in 0u64..500, yaw in -3.0f32..3.0) {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let base = Vec3::new(1.0, -2.0, 0.6);
            let release = StandUpConfig::for_profile(Profile::Official).scene;
            let g = target(&release, base, yaw, &mut rng);
            let d = g - base;
            prop_assert!((4.0..=6.0 + 1e-4).contains(&d.xy().norm()));
            prop_assert!(wrap_angle(d.y.atan2(d.x) - yaw).abs() <= std::f32::consts::FRAC_PI_2 + 1e-4);
            prop_assert!((0.7..=0.8).contains(&g.z));
            let paper = StandUpConfig::for_profile(Profile::Paper).scene;
            let d = target(&paper, base, yaw, &mut rng) - base;
            prop_assert!(d.x.abs() <= 5.0 && d.y.abs() <= 5.0 && d.xy().norm() >= 1.0);
        }
    }

    #[test]
    fn a_default_start_sits_the_pelvis_above_the_seat_facing_the_chair_heading() {
        let cfg = StandUpConfig::for_profile(Profile::Official).scene;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            let chair = default_chair(&cfg, &mut rng);
            assert!((0.2..=0.6).contains(&chair.seat.z));
            assert!((chair.yaw + std::f32::consts::FRAC_PI_2).abs() < 1e-6, "the release never turns it");
            let (pos, rot) = seated_root(&cfg, &chair);
            assert!((pos - chair.seat - Vec3::new(0.0, 0.0, 0.2)).norm() < 1e-6);
            assert!(wrap_angle(heading(&rot) - chair.yaw).abs() < 1e-5);
        }
    }

    #[test]
    fn loco_chairs_are_past_the_gate() {
        let cfg = StandUpConfig::for_profile(Profile::Paper).scene;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for _ in 0..200 {
            let c = loco_chair(&cfg, [0.5, 0.5], &mut rng);
            let d = (c.seat.xy() - nalgebra::Vector2::new(0.5, 0.5)).norm();
            assert!(d >= 1.5 && (0.2..=0.6).contains(&c.seat.z), "{c:?}");
        }
    }
}
