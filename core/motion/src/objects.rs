//! Object synthesis rules: how the release derives each clip's object (box, chair, bed or the
//! loco "far target") from its keys, and which root adjustments come with it (spec §8.3, §11.2).
//!
//! Every constant of the release is a named, documented field of a rule, recorded in the clip's
//! provenance when applied, instead of a magic number inside the importer.

use physhsi_math::{Quat, Vec3, heading, quat_to_xyzw};

use crate::clip::{Clip, ObjectKind, ObjectTrack};
use crate::pt::{PtArchive, PyValue};

/// A static scene box standing in for a synthesized object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectBox {
    /// Half extents in the box frame (m).
    pub half_extents: Vec3,
    /// Centre (world).
    pub centre: Vec3,
    /// Orientation (world): the object's heading only.
    pub rot: Quat,
}

/// Chair seat as a box: 0.5 × 0.5 m (the sitdown chair is 0.30–0.48 m square, spec §6.1; the
/// largest, so that no seated frame misses it), 2 cm thick, top face at the sitting point.
const CHAIR_HALF: [f32; 3] = [0.25, 0.25, 0.01];
/// The release's bed, `resources/objects/sofa.urdf` at actor scale 1 (spec §6.1), in the bed
/// frame whose origin is the lying point on the top face: x ∈ [−0.8, 0.8], y ∈ [−0.55, 0.25],
/// z ∈ [−0.3, 0]. The point is *not* the centre: the box reaches 0.55 m to one side and 0.25 m
/// to the other (centring it on the point put the lying clips' limbs inside it: 19 % of the
/// `data check` holds blew up, none with this box).
const BED_MIN: [f32; 3] = [-0.8, -0.55, -0.3];
const BED_MAX: [f32; 3] = [0.8, 0.25, 0.0];

/// The box of a chair or bed whose reference point is `point` with orientation `rot` (its
/// heading is used); `None` for carried boxes and the loco far target, which are not static
/// scenery.
pub fn object_box(kind: ObjectKind, point: Vec3, rot: &Quat) -> Option<ObjectBox> {
    let yaw = yaw_quat(heading(rot));
    let (min, max) = match kind {
        ObjectKind::Chair => {
            ([-CHAIR_HALF[0], -CHAIR_HALF[1], -2.0 * CHAIR_HALF[2]], [CHAIR_HALF[0], CHAIR_HALF[1], 0.0])
        }
        ObjectKind::Bed => (BED_MIN, BED_MAX),
        ObjectKind::Box | ObjectKind::FarTarget => return None,
    };
    let (min, max) = (Vec3::from(min), Vec3::from(max));
    Some(ObjectBox { half_extents: (max - min) / 2.0, centre: point + yaw * ((max + min) / 2.0), rot: yaw })
}

/// The lie-down rule of the release's liedown library.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BedRule {
    /// Added to the root z of every frame (release: −0.11 m).
    pub root_z_bias: f32,
    /// Bed point = last-frame pelvis + this world-x offset (release: −0.2 m), + the clip's
    /// `chair_height_offset` in z.
    pub x_offset: f32,
    /// Bed yaw (release: π, the quaternion (0, 0, −1, 0)).
    pub yaw: f32,
}

impl Default for BedRule {
    fn default() -> Self {
        Self { root_z_bias: -0.11, x_offset: -0.2, yaw: std::f32::consts::PI }
    }
}

/// The stand-up rule of the release's standup library.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StandUpRule {
    /// Shift the clip in xy so that its first frame is at the origin (release: yes).
    pub recentre_xy: bool,
    /// Chair point = first-frame pelvis (after re-centring and the clip's `base_height_bias`)
    /// + this offset (release: (0, 0.05, −0.18) m).
    pub chair_offset: [f32; 3],
    /// Chair yaw (release: −90°, stored as the non-unit quaternion (0, 0, −0.7017, 0.7017),
    /// normalised here).
    pub yaw: f32,
    /// Replace `base_height` by the absolute pelvis z, as the release's library does (the env
    /// still uses height above the ankles, a ≈5 cm inconsistency). Off by default.
    pub absolute_base_height: bool,
}

impl Default for StandUpRule {
    fn default() -> Self {
        Self {
            recentre_xy: true,
            chair_offset: [0.0, 0.05, -0.18],
            yaw: -std::f32::consts::FRAC_PI_2,
            absolute_base_height: false,
        }
    }
}

/// How a clip's object track is synthesised.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum ObjectRule {
    /// No object.
    None,
    /// carrybox: box centre = pelvis + `box_pos_local` (world axes) per frame; orientation =
    /// the pelvis heading (the data stores no box orientation).
    CarriedBox,
    /// loco clips: pelvis + the constant `box_pos_local` (10–13 m ahead), identity orientation.
    FarTarget,
    /// sitdown: chair point = `chair_pos` per frame; orientation = heading of `chair_quat`.
    ChairFromData,
    /// liedown: bed at the last frame, see [`BedRule`].
    BedAtLastFrame(BedRule),
    /// standup: chair at the first frame, see [`StandUpRule`].
    StandUpChair(StandUpRule),
}

impl ObjectRule {
    /// A short stable name, written into the clip's provenance and object track.
    pub fn name(&self) -> &'static str {
        match self {
            ObjectRule::None => "none",
            ObjectRule::CarriedBox => "carried_box",
            ObjectRule::FarTarget => "far_target",
            ObjectRule::ChairFromData => "chair_from_data",
            ObjectRule::BedAtLastFrame(_) => "bed_at_last_frame",
            ObjectRule::StandUpChair(_) => "stand_up_chair",
        }
    }

    /// The release's rule for a file, from its keys: `chair_pos` → chair, `chair_height_offset`
    /// → bed, `base_height_bias` → stand-up chair, `box_pos_local` → box, or the far target when
    /// that offset is constant over the clip.
    pub fn detect(archive: &PtArchive) -> Self {
        if archive.get("chair_pos").is_some() {
            ObjectRule::ChairFromData
        } else if archive.get("chair_height_offset").is_some() {
            ObjectRule::BedAtLastFrame(BedRule::default())
        } else if archive.get("base_height_bias").is_some() {
            ObjectRule::StandUpChair(StandUpRule::default())
        } else if let Some(t) = archive.tensor("box_pos_local") {
            let v = t.to_f64_vec().unwrap_or_default();
            let constant = v.chunks_exact(3).all(|c| v.len() >= 3 && c == &v[..3]);
            if constant { ObjectRule::FarTarget } else { ObjectRule::CarriedBox }
        } else {
            ObjectRule::None
        }
    }

    /// Applies the rule to a clip freshly built from `archive`: root adjustments first (recorded
    /// in the provenance), then the object track.
    pub fn apply(&self, archive: &PtArchive, clip: &mut Clip) -> Result<(), String> {
        let t = clip.frames();
        let kind_and_track: Option<(ObjectKind, Vec<Vec3>, Vec<Quat>)> = match *self {
            ObjectRule::None => None,
            ObjectRule::CarriedBox | ObjectRule::FarTarget => {
                let off = f32_rows(archive, "box_pos_local", t, 3)?;
                let pos = (0..t)
                    .map(|i| clip.root_pos_at(i) + Vec3::new(off[3 * i], off[3 * i + 1], off[3 * i + 2]));
                let (kind, quat): (ObjectKind, Vec<Quat>) = if *self == ObjectRule::CarriedBox {
                    (ObjectKind::Box, (0..t).map(|i| yaw_quat(heading(&clip.root_rot_at(i)))).collect())
                } else {
                    (ObjectKind::FarTarget, vec![Quat::identity(); t])
                };
                Some((kind, pos.collect(), quat))
            }
            ObjectRule::ChairFromData => {
                let p = f32_rows(archive, "chair_pos", t, 3)?;
                let q = f32_rows(archive, "chair_quat", 1, 4)?;
                let yaw = heading(&physhsi_math::quat_from_xyzw([q[0], q[1], q[2], q[3]]));
                let pos = p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
                Some((ObjectKind::Chair, pos, vec![yaw_quat(yaw); t]))
            }
            ObjectRule::BedAtLastFrame(r) => {
                let dz = scalar(archive, "chair_height_offset")?;
                shift_root(clip, Vec3::new(0.0, 0.0, r.root_z_bias), "bed_at_last_frame.root_z_bias");
                let last = clip.root_pos_at(t - 1);
                let bed = last + Vec3::new(r.x_offset, 0.0, dz);
                clip.provenance.adjustments.push(format!(
                    "object: bed = last-frame pelvis + ({}, 0, chair_height_offset {dz}), yaw {}",
                    r.x_offset, r.yaw
                ));
                Some((ObjectKind::Bed, vec![bed; t], vec![yaw_quat(r.yaw); t]))
            }
            ObjectRule::StandUpChair(r) => {
                let bias = scalar(archive, "base_height_bias")?;
                let first = clip.root_pos_at(0);
                let dxy = if r.recentre_xy { Vec3::new(-first.x, -first.y, 0.0) } else { Vec3::zeros() };
                shift_root(
                    clip,
                    dxy + Vec3::new(0.0, 0.0, bias),
                    "stand_up_chair.recentre_xy + base_height_bias",
                );
                if r.absolute_base_height {
                    for i in 0..t {
                        clip.base_height[i] = clip.root_pos[3 * i + 2];
                    }
                    clip.provenance.adjustments.push(
                        "base_height := absolute pelvis z (stand_up_chair.absolute_base_height)".into(),
                    );
                }
                let chair = clip.root_pos_at(0) + Vec3::from(r.chair_offset);
                clip.provenance.adjustments.push(format!(
                    "object: chair = first-frame pelvis + {:?}, yaw {}",
                    r.chair_offset, r.yaw
                ));
                Some((ObjectKind::Chair, vec![chair; t], vec![yaw_quat(r.yaw); t]))
            }
        };
        clip.object = kind_and_track.map(|(kind, pos, quat)| ObjectTrack {
            kind,
            pos: pos.iter().flat_map(|p| [p.x, p.y, p.z]).collect(),
            quat: quat.iter().flat_map(quat_to_xyzw).collect(),
            size: None,
            rule: self.name().to_owned(),
        });
        Ok(())
    }
}

/// The pure-yaw rotation by `yaw` about world z.
pub fn yaw_quat(yaw: f32) -> Quat {
    Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw)
}

fn shift_root(clip: &mut Clip, d: Vec3, rule: &str) {
    for p in clip.root_pos.chunks_exact_mut(3) {
        p[0] += d.x;
        p[1] += d.y;
        p[2] += d.z;
    }
    clip.provenance.adjustments.push(format!("root_pos += ({}, {}, {}) ({rule})", d.x, d.y, d.z));
}

fn f32_rows(archive: &PtArchive, key: &str, rows: usize, cols: usize) -> Result<Vec<f32>, String> {
    let t = archive.tensor(key).ok_or(format!("key {key:?} is missing or not a tensor"))?;
    let v = t
        .to_f32_vec()
        .ok_or(format!("key {key:?} has dtype {}, expected a float tensor", t.dtype().name()))?;
    if v.len() != rows * cols {
        return Err(format!("key {key:?} has shape {:?}, expected {rows}×{cols} values", t.shape()));
    }
    Ok(v)
}

fn scalar(archive: &PtArchive, key: &str) -> Result<f32, String> {
    match archive.get(key) {
        Some(PyValue::Tensor(t)) if t.numel() == 1 => {
            Ok(t.to_f32_vec().and_then(|v| v.first().copied()).unwrap_or(f32::NAN))
        }
        Some(v) => {
            v.as_f64().map(|x| x as f32).ok_or(format!("key {key:?} is a {}, expected a number", v.kind()))
        }
        None => Err(format!("key {key:?} is missing")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners(b: &ObjectBox) -> (Vec3, Vec3) {
        let mut lo = Vec3::repeat(f32::INFINITY);
        let mut hi = Vec3::repeat(f32::NEG_INFINITY);
        for k in 0..8 {
            let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
            let h = b.half_extents;
            let p = b.centre + b.rot * Vec3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        (lo, hi)
    }

    /// The release's sofa, yawed π as the liedown rule places it: its top face holds the lying
    /// point, and in world axes it reaches 0.25 m to −y and 0.55 m to +y (the bed frame's −y side
    /// is the long one), ±0.8 m in x, 0.3 m down.
    #[test]
    fn bed_box_is_the_release_sofa_around_its_lying_point() {
        let point = Vec3::new(1.0, 2.0, 0.4);
        let b = object_box(ObjectKind::Bed, point, &yaw_quat(std::f32::consts::PI)).unwrap();
        let (lo, hi) = corners(&b);
        let expect_lo = Vec3::new(0.2, 1.75, 0.1);
        let expect_hi = Vec3::new(1.8, 2.55, 0.4);
        assert!((lo - expect_lo).norm() < 1e-5 && (hi - expect_hi).norm() < 1e-5, "{lo:?} {hi:?}");
    }

    /// A chair seat has its top face at the sitting point and only the heading of the given
    /// orientation counts; carried boxes and far targets are not scenery.
    #[test]
    fn chair_box_tops_at_the_point_and_keeps_only_the_heading() {
        let point = Vec3::new(-1.0, 0.5, 0.45);
        let tilted = yaw_quat(0.3) * Quat::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.2);
        let b = object_box(ObjectKind::Chair, point, &tilted).unwrap();
        assert!(b.rot.angle_to(&yaw_quat(0.3)) < 1e-5);
        let (lo, hi) = corners(&b);
        assert!((hi.z - 0.45).abs() < 1e-6 && (lo.z - 0.43).abs() < 1e-6, "{lo:?} {hi:?}");
        assert!(((lo.xy() + hi.xy()) / 2.0 - point.xy()).norm() < 1e-5);
        assert!(object_box(ObjectKind::Box, point, &tilted).is_none());
        assert!(object_box(ObjectKind::FarTarget, point, &tilted).is_none());
    }
}
