//! The bed: a box from the ground up to its lying surface, described by the release's reference
//! point (spec §6.1, `sofa.urdf`: the origin on the top face, 0.25 m from the +y edge of the
//! 0.8 m wide box, centred along its 1.6 m length), and where it goes at a reset.
//!
//! Bed frame (the release's): +x along the length, the way a lying robot's head-to-feet
//! direction points; +y across it, toward the side the robot sits on and faces while seated.

use crate::config::{BedSize, SceneConfig};
use physhsi_core::motion::objects::yaw_quat;
use physhsi_core::sim::{ObjectId, World};
use physhsi_core::task::Snapshot;
use physhsi_core::task::kit::placement::{PlatformPlacement, platform_top};
use physhsi_core::task::kit::random::uniform;
use physhsi_math::Vec3;
use rand::Rng;

/// Name of the bed object in the scene.
pub const BED: &str = "bed";

/// The reference point lies this fraction of the half width from the box's centre line, toward
/// +y (the sofa: y ∈ [−0.55, 0.25] about the point, so 0.15 of its 0.4 m half width).
const POINT_TOWARD_SIDE: f32 = 0.375;

/// Draws after which a bed placement that keeps its clearance is given up.
const MAX_PLACEMENT_DRAWS: usize = 1000;

/// A bed placement: reference point (on the lying surface), heading of the bed's +x, size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BedPlacement {
    /// The reference point, on the top surface (world).
    pub point: Vec3,
    /// Heading of the bed's +x axis.
    pub yaw: f32,
    /// Length (x) and width (y).
    pub size: [f32; 2],
}

impl BedPlacement {
    /// The box as a platform: its top-surface centre lies off the reference point, toward −y.
    pub fn platform(&self) -> PlatformPlacement {
        let centre =
            self.point - yaw_quat(self.yaw) * Vec3::new(0.0, POINT_TOWARD_SIDE * 0.5 * self.size[1], 0.0);
        PlatformPlacement { seat: centre, yaw: self.yaw, size: self.size }
    }

    /// The box reaches from the ground up to the lying surface.
    pub fn thickness(&self) -> f32 {
        self.point.z
    }

    /// Adds the bed to `world`.
    pub fn build(&self, world: &mut World) -> anyhow::Result<ObjectId> {
        let (p, t) = (self.platform(), self.thickness());
        Ok(world.add_static_box(BED, p.half_extents(t), p.box_centre(t), p.rotation())?)
    }

    /// Moves the bed object `id` of `world` here.
    pub fn apply(&self, world: &mut World, id: ObjectId) -> anyhow::Result<()> {
        self.platform().apply(world, id, self.thickness())
    }

    /// Horizontal distance from `xy` to the bed's footprint (0 inside it).
    pub fn footprint_distance(&self, xy: [f32; 2]) -> f32 {
        let p = self.platform();
        let local = yaw_quat(-self.yaw) * (Vec3::new(xy[0], xy[1], 0.0) - Vec3::new(p.seat.x, p.seat.y, 0.0));
        let dx = (local.x.abs() - 0.5 * self.size[0]).max(0.0);
        let dy = (local.y.abs() - 0.5 * self.size[1]).max(0.0);
        dx.hypot(dy)
    }
}

/// The bed's reference point (world) and the heading of its +x in `s`, `None` without a bed.
pub fn bed_seat(s: &Snapshot) -> Option<(Vec3, f32)> {
    let (top, yaw) = platform_top(s, BED)?;
    let half_width = s.object(BED)?.half_extents.y;
    Some((top + yaw_quat(yaw) * Vec3::new(0.0, POINT_TOWARD_SIDE * half_width, 0.0), yaw))
}

/// Where a lying pelvis rests: `lie_offset` along the bed's +x from its reference point.
pub fn lying_spot(s: &Snapshot, lie_offset: f32) -> Option<(Vec3, f32)> {
    let (point, yaw) = bed_seat(s)?;
    Some((point + yaw_quat(yaw) * Vec3::new(lie_offset, 0.0, 0.0), yaw))
}

/// Draws a bed size.
pub fn random_size(size: &BedSize, rng: &mut impl Rng) -> [f32; 2] {
    match size {
        BedSize::Independent { length, width } => [uniform(rng, *length), uniform(rng, *width)],
        BedSize::Scaled { base, scale } => {
            let s = uniform(rng, *scale);
            [base[0] * s, base[1] * s]
        }
    }
}

/// A bed anywhere in the task space around the pelvis at `pelvis_xy`, its sitting side (+y)
/// roughly facing the robot, its footprint at least `clearance` away; an error naming the keys
/// if no draw keeps the clearance.
pub fn random_bed(
    cfg: &SceneConfig,
    pelvis_xy: [f32; 2],
    rng: &mut impl Rng,
) -> anyhow::Result<BedPlacement> {
    let rule = cfg.around_robot();
    for _ in 0..MAX_PLACEMENT_DRAWS {
        let (dx, dy, yaw) = rule.draw(rng);
        let bed = BedPlacement {
            point: Vec3::new(pelvis_xy[0] + dx, pelvis_xy[1] + dy, uniform(rng, cfg.height)),
            yaw: yaw - std::f32::consts::FRAC_PI_2,
            size: random_size(&cfg.size, rng),
        };
        if bed.footprint_distance(pelvis_xy) >= cfg.clearance {
            return Ok(bed);
        }
    }
    anyhow::bail!(
        "lie_down: no bed in {MAX_PLACEMENT_DRAWS} draws of task.scene.offset = {:?} and task.scene.size stays \
         task.scene.clearance = {} m from the robot",
        cfg.offset,
        cfg.clearance
    )
}

/// A bed at the point and heading a clip has, with a size drawn until its footprint keeps
/// `clearance` from `pelvis_xy` (the smallest size after that many draws).
pub fn clip_bed(
    cfg: &SceneConfig,
    point: Vec3,
    yaw: f32,
    pelvis_xy: [f32; 2],
    rng: &mut impl Rng,
) -> BedPlacement {
    let mut bed = BedPlacement { point, yaw, size: random_size(&cfg.size, rng) };
    for _ in 0..MAX_PLACEMENT_DRAWS {
        if bed.footprint_distance(pelvis_xy) >= cfg.clearance {
            break;
        }
        bed.size = random_size(&cfg.size, rng);
    }
    bed
}

/// `s` with the release's sofa (1.6 × 0.8 m) as the bed, its reference point at `point`, its +x
/// at heading `yaw`, reaching down to the ground.
#[cfg(test)]
pub(crate) fn test_bed(mut s: Snapshot, point: Vec3, yaw: f32) -> Snapshot {
    let bed = BedPlacement { point, yaw, size: [1.6, 0.8] };
    let (p, t) = (bed.platform(), bed.thickness());
    s.objects.push(physhsi_core::task::ObjectSnapshot {
        name: BED.into(),
        pose: physhsi_core::task::Pose::new(p.box_centre(t), p.rotation()),
        lin_vel: Vec3::zeros(),
        ang_vel: Vec3::zeros(),
        half_extents: p.half_extents(t),
        enabled: true,
    });
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LieDownConfig;
    use physhsi_core::Profile;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_math::wrap_angle;
    use proptest::prelude::*;
    use rand::SeedableRng;

    /// The release's sofa at scale 1, yawed π as the liedown clips have it: x ∈ point ± 0.8,
    /// y from point − 0.25 to point + 0.55 in world axes (the bed's +y is world −y), top at
    /// the point, bottom on the ground; the same box `physhsi_motion` gives the clips.
    #[test]
    fn the_bed_box_is_the_release_sofa_around_its_reference_point() {
        let point = Vec3::new(1.0, 2.0, 0.3);
        let bed = BedPlacement { point, yaw: std::f32::consts::PI, size: [1.6, 0.8] };
        let p = bed.platform();
        let (c, h) = (p.box_centre(bed.thickness()), p.half_extents(bed.thickness()));
        assert!((c - Vec3::new(1.0, 2.15, 0.15)).norm() < 1e-5, "{c:?}");
        assert!((h - Vec3::new(0.8, 0.4, 0.15)).norm() < 1e-5, "{h:?}");
        let motion = physhsi_core::motion::objects::object_box(
            physhsi_core::motion::clip::ObjectKind::Bed,
            point,
            &yaw_quat(std::f32::consts::PI),
        )
        .unwrap();
        assert!(
            (motion.centre.xy() - c.xy()).norm() < 1e-5 && (motion.half_extents.xy() - h.xy()).norm() < 1e-5
        );
        // Read back from a snapshot, the reference point and the heading come out again.
        let s = test_bed(resting_snapshot(), point, std::f32::consts::PI);
        let (seat, yaw) = bed_seat(&s).unwrap();
        assert!((seat - point).norm() < 1e-5 && wrap_angle(yaw - std::f32::consts::PI).abs() < 1e-5);
        let (spot, _) = lying_spot(&s, -0.2).unwrap();
        assert!((spot - Vec3::new(1.2, 2.0, 0.3)).norm() < 1e-5, "the clips' pelvis ends +0.2 m in world x");
    }

    #[test]
    fn footprint_distance_is_zero_inside_and_euclidean_outside() {
        let bed = BedPlacement { point: Vec3::new(0.0, 0.15, 0.4), yaw: 0.0, size: [1.6, 0.8] };
        // The box spans x ∈ [−0.8, 0.8], y ∈ [−0.4, 0.4].
        assert_eq!(bed.footprint_distance([0.3, -0.2]), 0.0);
        assert!((bed.footprint_distance([0.0, 0.9]) - 0.5).abs() < 1e-5);
        assert!((bed.footprint_distance([1.1, -0.8]) - 0.5).abs() < 1e-5);
    }

    proptest! {
        /// Every random bed keeps its clearance, lies in the configured ranges, and turns its
        /// sitting side (+y) toward the robot within the spread.
        #[test]
        fn random_beds_keep_the_clearance_and_face_the_robot(seed in 0u64..10_000, x in -3.0f32..3.0, y in -3.0f32..3.0) {
            for profile in [Profile::Paper, Profile::Official] {
                let cfg = LieDownConfig::for_profile(profile).scene;
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                let bed = random_bed(&cfg, [x, y], &mut rng).unwrap();
                prop_assert!(bed.footprint_distance([x, y]) >= cfg.clearance);
                prop_assert!((cfg.height[0]..=cfg.height[1]).contains(&bed.point.z));
                let (dx, dy) = (bed.point.x - x, bed.point.y - y);
                prop_assert!(dx >= cfg.offset[0] - 1e-4 && dx <= cfg.offset[1] + 1e-4);
                prop_assert!(dy >= cfg.offset[0] - 1e-4 && dy <= cfg.offset[1] + 1e-4);
                let side = bed.yaw + std::f32::consts::FRAC_PI_2;
                prop_assert!(wrap_angle(side - (-dy).atan2(-dx)).abs() <= cfg.yaw_spread + 1e-4);
            }
        }
    }
}
