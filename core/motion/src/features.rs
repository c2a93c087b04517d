//! The discriminator's per-frame features, computed by one function from a plain
//! [`KinematicFrame`] so that reference data and simulator state give identical vectors.
//!
//! Layouts ([`AmpLayout`]):
//! - [`AmpLayout::Paper`] (57): `[h, v_b, ω_b, g_b, θ, p_ee_b, p_obj_b]` as printed in the paper
//!   (1 + 3 + 3 + 3 + 29 + 15 + 3); zeros when there is no object. The object position is
//!   clamped like the release's (beyond `object_radius` horizontally: xy rescaled to it, z = 0):
//!   the paper prints no clamp, but without one the feature separates reference from policy by
//!   itself — the loco clips carry the release's fake target 10–13 m away, the sitDown clips a
//!   chair within 1.23 m, while training chairs lie mostly in between (issue 7, F1).
//! - release (spec §3.1), common part `[h, θ, p_ee_b, v_b, ω_b, rot6d]` with
//!   rot6d = tan-norm of the heading-free pelvis rotation:
//!   [`AmpLayout::CarryBox`] (60, box after the end effectors, clamped at 0.7 m),
//!   [`AmpLayout::Chair`] (61, object position and chair yaw difference at the end, with far
//!   clamp, near mask and the stand-up marker switch), [`AmpLayout::StyleLoco`] (57, no object).

use physhsi_math::{
    Quat, Vec3, heading, projected_gravity, remove_heading, tan_norm_6d, to_local, wrap_angle,
};

use crate::joints::{NUM_END_EFFECTORS, NUM_JOINTS};

/// A pose of an object (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectPose {
    /// World position.
    pub pos: Vec3,
    /// World orientation.
    pub rot: Quat,
}

/// Everything the features need about one instant, from data or from the simulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicFrame<'a> {
    /// Pelvis world position.
    pub root_pos: Vec3,
    /// Pelvis world orientation.
    pub root_rot: Quat,
    /// Pelvis linear velocity, world frame.
    pub lin_vel: Vec3,
    /// Pelvis angular velocity, world frame.
    pub ang_vel: Vec3,
    /// Base height h: pelvis z minus the lower ankle-pitch frame z (see [`base_height_above_ankles`]).
    pub base_height: f32,
    /// Joint positions, project joint order.
    pub joint_pos: &'a [f32],
    /// World positions of the end effectors: left palm, right palm, left ankle pitch, right ankle
    /// pitch, head (mid360).
    pub end_effectors: [Vec3; NUM_END_EFFECTORS],
    /// The interaction object (box, chair, bed), if any.
    pub object: Option<ObjectPose>,
    /// The stand-up goal marker (world position), if any.
    pub marker: Option<Vec3>,
}

/// h as the release defines it: pelvis z − min(z of the two ankle-pitch frames).
pub fn base_height_above_ankles(root_pos: &Vec3, left_ankle: &Vec3, right_ankle: &Vec3) -> f32 {
    root_pos.z - left_ankle.z.min(right_ankle.z)
}

/// The release's clamp of the object direction in the chair layouts.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChairFeature {
    /// Beyond this horizontal distance the xy is rescaled to it, z and the yaw term set to 0
    /// (sitdown 0.7 m, liedown and standup 1.5 m).
    pub far_radius: f32,
    /// At or below this horizontal distance the xy is zeroed (liedown 0.2 m, standup 0.05 m).
    pub near_mask: Option<f32>,
    /// standup: above pelvis z 0.7 m and 3-D chair distance > 1.5 m, use the marker direction.
    pub marker_switch: bool,
}

/// Discriminator feature layout.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "layout")]
pub enum AmpLayout {
    /// The paper's 57-D `[h, v, ω, g, θ, p_ee, p_obj]`, the object clamped at `object_radius`.
    Paper {
        /// Horizontal object distance beyond which xy is rescaled to it and z set to 0 (the
        /// release's radius of the task: 0.7 m box and chair, 1.5 m bed and stand-up chair).
        object_radius: f32,
        /// The release's stand-up marker switch ([`ChairFeature::marker_switch`]): once the
        /// pelvis is up and the chair far, the object entry is the goal marker's direction.
        #[serde(default)]
        marker_switch: bool,
    },
    /// The release's carrybox 60-D layout (box clamped at [`CARRY_BOX_RADIUS`]).
    CarryBox,
    /// The release's 61-D chair/bed layout.
    Chair(ChairFeature),
    /// The release's 57-D styleloco layout (no object).
    StyleLoco,
}

/// carrybox: box positions beyond this horizontal distance are rescaled to it (z = 0).
pub const CARRY_BOX_RADIUS: f32 = 0.7;
/// standup marker switch: pelvis height threshold.
pub const MARKER_SWITCH_HEIGHT: f32 = 0.7;
/// standup marker switch: chair distance threshold and marker radius.
pub const MARKER_SWITCH_DISTANCE: f32 = 1.5;

impl AmpLayout {
    /// The paper's layout with the chair clamped at the release's sit-down radius (0.7 m).
    pub const PAPER_SIT_DOWN: AmpLayout = AmpLayout::Paper { object_radius: 0.7, marker_switch: false };
    /// The paper's layout for stand-up: the chair clamped at the release's stand-up radius
    /// (1.5 m) and the release's marker switch, so that walking away from the chair toward the
    /// goal looks like the loco clips walking toward their far target (issue 7, F1).
    pub const PAPER_STAND_UP: AmpLayout = AmpLayout::Paper { object_radius: 1.5, marker_switch: true };
    /// The paper's layout for lie-down: the bed clamped at the release's lie-down radius
    /// (1.5 m).
    pub const PAPER_LIE_DOWN: AmpLayout = AmpLayout::Paper { object_radius: 1.5, marker_switch: false };

    /// The release's sitdown layout (far 0.7 m, no near mask).
    pub const SIT_DOWN: AmpLayout =
        AmpLayout::Chair(ChairFeature { far_radius: 0.7, near_mask: None, marker_switch: false });
    /// The release's liedown layout (far 1.5 m, near mask 0.2 m).
    pub const LIE_DOWN: AmpLayout =
        AmpLayout::Chair(ChairFeature { far_radius: 1.5, near_mask: Some(0.2), marker_switch: false });
    /// The release's standup layout (far 1.5 m, near mask 0.05 m, marker switch).
    pub const STAND_UP: AmpLayout =
        AmpLayout::Chair(ChairFeature { far_radius: 1.5, near_mask: Some(0.05), marker_switch: true });

    /// The release's layout for a task name (`carrybox`, `sitdown`, `liedown`, `standup`,
    /// `styleloco*`).
    pub fn release_for_task(task: &str) -> Option<Self> {
        Some(match task {
            "carrybox" | "carrybox_resume" => AmpLayout::CarryBox,
            "sitdown" => Self::SIT_DOWN,
            "liedown" => Self::LIE_DOWN,
            "standup" => Self::STAND_UP,
            t if t.starts_with("styleloco") => AmpLayout::StyleLoco,
            _ => return None,
        })
    }

    /// Features per frame.
    pub fn dim(&self) -> usize {
        match self {
            AmpLayout::Paper { .. } => 57,
            AmpLayout::CarryBox => 60,
            AmpLayout::Chair(_) => 61,
            AmpLayout::StyleLoco => 57,
        }
    }

    /// Index of a feature that is an angle (interpolated with wrapping), if any.
    pub fn angle_index(&self) -> Option<usize> {
        matches!(self, AmpLayout::Chair(_)).then_some(60)
    }

    /// Named slices `(name, size)` in order, for schemas and printing.
    pub fn schema(&self) -> Vec<(&'static str, usize)> {
        let ee = 3 * NUM_END_EFFECTORS;
        match self {
            AmpLayout::Paper { .. } => vec![
                ("h", 1),
                ("v_b", 3),
                ("w_b", 3),
                ("g_b", 3),
                ("q", NUM_JOINTS),
                ("p_ee_b", ee),
                ("p_obj_b", 3),
            ],
            AmpLayout::CarryBox => vec![
                ("h", 1),
                ("q", NUM_JOINTS),
                ("p_ee_b", ee),
                ("p_box_b", 3),
                ("v_b", 3),
                ("w_b", 3),
                ("rot6d", 6),
            ],
            AmpLayout::Chair(_) => vec![
                ("h", 1),
                ("q", NUM_JOINTS),
                ("p_ee_b", ee),
                ("v_b", 3),
                ("w_b", 3),
                ("rot6d", 6),
                ("p_obj_b", 3),
                ("yaw_diff", 1),
            ],
            AmpLayout::StyleLoco => {
                vec![("h", 1), ("q", NUM_JOINTS), ("p_ee_b", ee), ("v_b", 3), ("w_b", 3), ("rot6d", 6)]
            }
        }
    }

    /// Writes the features of `f` into `out` (length [`AmpLayout::dim`]).
    ///
    /// # Errors
    /// If `out` has the wrong length or `f.joint_pos` is not 29 long.
    pub fn compute(&self, f: &KinematicFrame<'_>, out: &mut [f32]) -> Result<(), String> {
        if out.len() != self.dim() {
            return Err(format!("feature buffer has {} slots, layout needs {}", out.len(), self.dim()));
        }
        if f.joint_pos.len() != NUM_JOINTS {
            return Err(format!("{} joint positions, expected {NUM_JOINTS}", f.joint_pos.len()));
        }
        let mut w = Writer { out, at: 0 };
        let BaseQuantities { lin_vel: v_b, ang_vel: w_b, gravity, rot6d, end_effectors: ee, object } =
            BaseQuantities::of(f);
        let obj_b = object.map(|(p, _)| p);
        match self {
            AmpLayout::Paper { object_radius, marker_switch } => {
                w.put(&[f.base_height]);
                w.vec(&v_b);
                w.vec(&w_b);
                w.vec(&gravity);
                w.put(f.joint_pos);
                ee.iter().for_each(|p| w.vec(p));
                let p = match marker_direction(*marker_switch, f) {
                    Some(toward_marker) => toward_marker,
                    None => clamp_far(obj_b.unwrap_or_else(Vec3::zeros), *object_radius).0,
                };
                w.vec(&p);
            }
            AmpLayout::CarryBox | AmpLayout::Chair(_) | AmpLayout::StyleLoco => {
                w.put(&[f.base_height]);
                w.put(f.joint_pos);
                ee.iter().for_each(|p| w.vec(p));
                if *self == AmpLayout::CarryBox {
                    let b = obj_b.unwrap_or_else(Vec3::zeros);
                    let (b, _) = clamp_far(b, CARRY_BOX_RADIUS);
                    w.vec(&b);
                }
                w.vec(&v_b);
                w.vec(&w_b);
                w.put(&rot6d);
                if let AmpLayout::Chair(c) = self {
                    let (p, yaw) = chair_feature(c, f, obj_b);
                    w.vec(&p);
                    w.put(&[yaw]);
                }
            }
        }
        Ok(())
    }
}

/// The derived quantities in the pelvis (base) frame, shared by every layout and by the tasks'
/// observations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseQuantities {
    /// Pelvis linear velocity in the base frame.
    pub lin_vel: Vec3,
    /// Pelvis angular velocity in the base frame.
    pub ang_vel: Vec3,
    /// Gravity direction (0, 0, −1) in the base frame.
    pub gravity: Vec3,
    /// Tan-norm 6D of the heading-free pelvis rotation.
    pub rot6d: [f32; 6],
    /// End-effector positions in the base frame.
    pub end_effectors: [Vec3; NUM_END_EFFECTORS],
    /// Object position and tan-norm 6D orientation in the base frame.
    pub object: Option<(Vec3, [f32; 6])>,
}

impl BaseQuantities {
    /// Computes the base-frame quantities of a frame.
    pub fn of(f: &KinematicFrame<'_>) -> Self {
        let inv = f.root_rot.inverse();
        Self {
            lin_vel: inv * f.lin_vel,
            ang_vel: inv * f.ang_vel,
            gravity: projected_gravity(&f.root_rot),
            rot6d: tan_norm_6d(&remove_heading(&f.root_rot)),
            end_effectors: f.end_effectors.map(|p| to_local(&f.root_pos, &f.root_rot, &p)),
            object: f
                .object
                .map(|o| (to_local(&f.root_pos, &f.root_rot, &o.pos), tan_norm_6d(&(inv * o.rot)))),
        }
    }
}

struct Writer<'o> {
    out: &'o mut [f32],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, v: &[f32]) {
        self.out[self.at..self.at + v.len()].copy_from_slice(v);
        self.at += v.len();
    }

    fn vec(&mut self, v: &Vec3) {
        self.put(&[v.x, v.y, v.z]);
    }
}

/// Rescales xy to `radius` and zeroes z when the horizontal norm exceeds it; returns whether it
/// clamped.
fn clamp_far(p: Vec3, radius: f32) -> (Vec3, bool) {
    let n = p.xy().norm();
    if n > radius { (Vec3::new(p.x / n * radius, p.y / n * radius, 0.0), true) } else { (p, false) }
}

/// The release's stand-up marker switch: with `enabled`, a frame whose pelvis is above
/// [`MARKER_SWITCH_HEIGHT`] and whose chair is more than [`MARKER_SWITCH_DISTANCE`] away (3-D)
/// has the goal marker's horizontal direction, rescaled to that distance, as its object entry.
fn marker_direction(enabled: bool, f: &KinematicFrame<'_>) -> Option<Vec3> {
    let (obj, m) = (f.object?, f.marker?);
    if !enabled
        || f.root_pos.z <= MARKER_SWITCH_HEIGHT
        || (obj.pos - f.root_pos).norm() <= MARKER_SWITCH_DISTANCE
    {
        return None;
    }
    let d = to_local(&f.root_pos, &f.root_rot, &m);
    let n = d.xy().norm().max(1e-9);
    Some(Vec3::new(d.x / n * MARKER_SWITCH_DISTANCE, d.y / n * MARKER_SWITCH_DISTANCE, 0.0))
}

fn chair_feature(c: &ChairFeature, f: &KinematicFrame<'_>, obj_b: Option<Vec3>) -> (Vec3, f32) {
    let Some((obj, p)) = f.object.zip(obj_b) else {
        return (Vec3::zeros(), 0.0);
    };
    if let Some(toward_marker) = marker_direction(c.marker_switch, f) {
        return (toward_marker, 0.0);
    }
    let (mut p, clamped) = clamp_far(p, c.far_radius);
    if clamped {
        return (p, 0.0);
    }
    if let Some(near) = c.near_mask
        && p.xy().norm() <= near
    {
        p.x = 0.0;
        p.y = 0.0;
    }
    (p, wrap_angle(heading(&obj.rot) - heading(&f.root_rot)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn frame(q: &[f32], object: Option<ObjectPose>) -> KinematicFrame<'_> {
        let root_rot = Quat::from_axis_angle(&Vector3::z_axis(), std::f32::consts::FRAC_PI_2);
        KinematicFrame {
            root_pos: Vec3::new(1.0, 2.0, 0.8),
            root_rot,
            lin_vel: Vec3::new(0.0, 1.0, 0.0),
            ang_vel: Vec3::new(0.0, 0.0, 0.5),
            base_height: 0.75,
            joint_pos: q,
            end_effectors: [Vec3::new(1.0, 2.3, 0.8); 5],
            object,
            marker: None,
        }
    }

    #[test]
    fn every_layout_fills_exactly_its_schema() {
        for l in [
            AmpLayout::PAPER_SIT_DOWN,
            AmpLayout::CarryBox,
            AmpLayout::SIT_DOWN,
            AmpLayout::LIE_DOWN,
            AmpLayout::STAND_UP,
            AmpLayout::StyleLoco,
        ] {
            let total: usize = l.schema().iter().map(|(_, n)| n).sum();
            assert_eq!(total, l.dim(), "{l:?}");
            let q = [0.0; NUM_JOINTS];
            let mut out = vec![f32::NAN; l.dim()];
            l.compute(&frame(&q, None), &mut out).expect("fits");
            assert!(out.iter().all(|v| v.is_finite()), "{l:?} left a slot unwritten");
            assert!(l.compute(&frame(&q, None), &mut vec![0.0; l.dim() + 1]).is_err());
        }
        assert_eq!(AmpLayout::PAPER_SIT_DOWN.dim(), 57);
        assert_eq!(AmpLayout::CarryBox.dim(), 60);
        assert_eq!(AmpLayout::SIT_DOWN.dim(), 61);
        assert_eq!(AmpLayout::StyleLoco.dim(), 57);
    }

    #[test]
    fn paper_layout_hand_values() {
        // Pelvis yawed +90°: world +y is base +x.
        let q: Vec<f32> = (0..NUM_JOINTS).map(|j| j as f32 * 0.01).collect();
        let obj = ObjectPose { pos: Vec3::new(1.0, 3.0, 0.8), rot: Quat::identity() };
        let mut out = vec![0.0; 57];
        AmpLayout::PAPER_SIT_DOWN.compute(&frame(&q, Some(obj)), &mut out).expect("fits");
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
        assert_eq!(out[0], 0.75);
        assert!(close(&out[1..4], &[1.0, 0.0, 0.0]), "v_b {:?}", &out[1..4]);
        assert!(close(&out[4..7], &[0.0, 0.0, 0.5]), "w_b {:?}", &out[4..7]);
        assert!(close(&out[7..10], &[0.0, 0.0, -1.0]), "g_b {:?}", &out[7..10]);
        assert!(close(&out[10..39], &q));
        assert!(close(&out[39..42], &[0.3, 0.0, 0.0]), "ee {:?}", &out[39..42]);
        assert!(close(&out[54..57], &[0.7, 0.0, 0.0]), "obj clamped to 0.7 m: {:?}", &out[54..57]);
        // Within the radius the object is kept as it is.
        let near = ObjectPose { pos: Vec3::new(1.0, 2.5, 0.5), rot: Quat::identity() };
        AmpLayout::PAPER_SIT_DOWN.compute(&frame(&q, Some(near)), &mut out).expect("fits");
        assert!(close(&out[54..57], &[0.5, 0.0, -0.3]), "obj {:?}", &out[54..57]);
    }

    #[test]
    fn base_frame_object_orientation() {
        let q = [0.0; NUM_JOINTS];
        // Object yawed like the pelvis (+90°): identity in the base frame → 6D (1,0,0, 0,0,1).
        let rot = Quat::from_axis_angle(&Vector3::z_axis(), std::f32::consts::FRAC_PI_2);
        let b = BaseQuantities::of(&frame(&q, Some(ObjectPose { pos: Vec3::new(1.0, 2.0, 0.8), rot })));
        let (p, r6) = b.object.expect("object");
        assert!(p.norm() < 1e-6);
        let expect = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        assert!(r6.iter().zip(expect).all(|(a, e)| (a - e).abs() < 1e-6), "{r6:?}");
        // Heading-free rotation of a pure yaw is the identity too.
        assert!(b.rot6d.iter().zip(expect).all(|(a, e)| (a - e).abs() < 1e-6));
    }

    #[test]
    fn carry_box_clamp_and_chair_masks() {
        let q = [0.0; NUM_JOINTS];
        // Box 2 m ahead of the pelvis (world +y = base +x), 0.3 m up: clamped to (0.7, 0, 0).
        let far = ObjectPose { pos: Vec3::new(1.0, 4.0, 1.1), rot: Quat::identity() };
        let mut out = vec![0.0; 60];
        AmpLayout::CarryBox.compute(&frame(&q, Some(far)), &mut out).expect("fits");
        assert!((out[45] - 0.7).abs() < 1e-6 && out[46].abs() < 1e-6 && out[47] == 0.0, "{:?}", &out[45..48]);
        // Within 0.7 m the box position is kept.
        let near = ObjectPose { pos: Vec3::new(1.0, 2.5, 1.1), rot: Quat::identity() };
        AmpLayout::CarryBox.compute(&frame(&q, Some(near)), &mut out).expect("fits");
        assert!((out[45] - 0.5).abs() < 1e-6 && (out[47] - 0.3).abs() < 1e-6);
        // Chair yaw difference: chair yaw 0, pelvis yaw +90° → −90°.
        let mut out = vec![0.0; 61];
        AmpLayout::LIE_DOWN.compute(&frame(&q, Some(near)), &mut out).expect("fits");
        assert!((out[60] + std::f32::consts::FRAC_PI_2).abs() < 1e-5, "yaw {}", out[60]);
        // liedown near mask: 0.1 m away → xy zeroed, z kept.
        let on = ObjectPose { pos: Vec3::new(1.0, 2.1, 0.5), rot: Quat::identity() };
        AmpLayout::LIE_DOWN.compute(&frame(&q, Some(on)), &mut out).expect("fits");
        assert_eq!((out[57], out[58]), (0.0, 0.0));
        assert!((out[59] + 0.3).abs() < 1e-6);
        // sitdown has no near mask.
        AmpLayout::SIT_DOWN.compute(&frame(&q, Some(on)), &mut out).expect("fits");
        assert!((out[57] - 0.1).abs() < 1e-6);
        // Far chair: rescaled, z and yaw zeroed.
        AmpLayout::SIT_DOWN.compute(&frame(&q, Some(far)), &mut out).expect("fits");
        assert!((out[57] - 0.7).abs() < 1e-6 && out[59] == 0.0 && out[60] == 0.0);
    }

    #[test]
    fn stand_up_marker_switch() {
        let q = [0.0; NUM_JOINTS];
        let chair = ObjectPose { pos: Vec3::new(1.0, 5.0, 0.4), rot: Quat::identity() };
        let mut f = frame(&q, Some(chair));
        // Marker at world −x of the pelvis = base −y... world (−1, 0) offset → base (0, +1).
        f.marker = Some(Vec3::new(0.0, 2.0, 0.75));
        let mut out = vec![0.0; 61];
        AmpLayout::STAND_UP.compute(&f, &mut out).expect("fits");
        assert!(out[57].abs() < 1e-6 && (out[58] - 1.5).abs() < 1e-6, "{:?}", &out[57..61]);
        // Seated (pelvis below 0.7 m): the chair is used, clamped to 1.5 m along base +x.
        f.root_pos.z = 0.5;
        AmpLayout::STAND_UP.compute(&f, &mut out).expect("fits");
        assert!((out[57] - 1.5).abs() < 1e-5 && out[58].abs() < 1e-5, "{:?}", &out[57..61]);
    }

    /// The paper layout of stand-up switches the same way (its object entry is the last 3
    /// values); sit-down's paper layout never switches.
    #[test]
    fn paper_stand_up_layout_switches_to_the_marker_and_sit_down_does_not() {
        let q = [0.0; NUM_JOINTS];
        let chair = ObjectPose { pos: Vec3::new(1.0, 5.0, 0.4), rot: Quat::identity() };
        let mut f = frame(&q, Some(chair));
        f.marker = Some(Vec3::new(0.0, 2.0, 0.75));
        let mut out = vec![0.0; 57];
        AmpLayout::PAPER_STAND_UP.compute(&f, &mut out).expect("fits");
        assert!(out[54].abs() < 1e-6 && (out[55] - 1.5).abs() < 1e-6 && out[56] == 0.0, "{:?}", &out[54..]);
        AmpLayout::PAPER_SIT_DOWN.compute(&f, &mut out).expect("fits");
        assert!((out[54] - 0.7).abs() < 1e-5 && out[55].abs() < 1e-5, "{:?}", &out[54..]);
        // Pelvis down (seated): the chair, clamped to 1.5 m.
        f.root_pos.z = 0.5;
        AmpLayout::PAPER_STAND_UP.compute(&f, &mut out).expect("fits");
        assert!((out[54] - 1.5).abs() < 1e-5 && out[55].abs() < 1e-5, "{:?}", &out[54..]);
    }
}
