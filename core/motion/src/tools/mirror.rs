//! Left–right mirroring of a clip: the whole scene reflected in the world's x–z plane
//! (y → −y), so a sidestep to the left becomes one to the right and a left-foot lead a
//! right-foot one. A cheap way to double a style's data or make a new one from it.
//!
//! What changes, for a reflection S = diag(1, −1, 1):
//! - positions (pelvis, body offsets in world axes, the object): y negated;
//! - orientations (pelvis, object), R ↦ S R S: the quaternion (x, y, z, w) becomes
//!   (−x, y, −z, w);
//! - joints and bodies: every `left_…` value moves to its `right_…` partner and back; a joint
//!   turning about the x axis (`…roll…`) or the z axis (`…yaw…`) changes sign, one turning
//!   about y (`…pitch…`, knees, elbows) keeps it. This is the Unitree naming of the G1, whose
//!   URDF is mirror-symmetric (each right joint's origin is its left partner's with y and the
//!   roll and yaw angles negated), checked against the URDF's axes in `tests/`.
//!
//! Key frames, labels and the base height stay; source values the canonical layout does not
//! interpret (`extras`) cannot be mirrored and are dropped, which the provenance records.

use crate::clip::Clip;

/// How a mirrored joint takes its partner's value: `partner` index and `sign`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointMirror {
    /// Index of the joint whose value this joint takes.
    pub partner: usize,
    /// +1 for joints about y, −1 for joints about x or z.
    pub sign: i8,
}

/// The partner of a left/right name (`left_…` ↔ `right_…`), or the name itself.
fn partner_name(name: &str) -> String {
    if let Some(rest) = name.strip_prefix("left_") {
        format!("right_{rest}")
    } else if let Some(rest) = name.strip_prefix("right_") {
        format!("left_{rest}")
    } else {
        name.to_owned()
    }
}

/// The sign a joint's value takes under the reflection, from the axis its name gives.
fn joint_sign(name: &str) -> Result<i8, String> {
    if name.contains("roll") || name.contains("yaw") {
        Ok(-1)
    } else if name.contains("pitch") || name.contains("knee") || name.contains("elbow") {
        Ok(1)
    } else {
        Err(format!("joint {name:?}: its axis is not in its name (expected roll, yaw, pitch, knee or elbow)"))
    }
}

/// Where each joint of `names` takes its mirrored value from.
pub fn joint_mirror(names: &[String]) -> Result<Vec<JointMirror>, String> {
    names
        .iter()
        .map(|n| Ok(JointMirror { partner: partner_index(names, n, "joint")?, sign: joint_sign(n)? }))
        .collect()
}

/// Index of `name`'s partner among `names`; `what` names the kind in the error.
fn partner_index(names: &[String], name: &str, what: &str) -> Result<usize, String> {
    let p = partner_name(name);
    names
        .iter()
        .position(|m| *m == p)
        .ok_or_else(|| format!("{what} {name:?} has no partner {p:?} in the clip"))
}

fn reflect_positions(values: &mut [f32]) {
    values.chunks_exact_mut(3).for_each(|p| p[1] = -p[1]);
}

fn reflect_quaternions(values: &mut [f32]) {
    values.chunks_exact_mut(4).for_each(|q| {
        q[0] = -q[0];
        q[2] = -q[2];
    });
}

/// `values` as rows of `partner.len()` columns of `group` values each, with column c of every
/// row taken from column `partner[c]` and multiplied by `sign(c)`.
fn permute_columns(values: &[f32], partner: &[usize], group: usize, sign: impl Fn(usize) -> f32) -> Vec<f32> {
    let row = partner.len() * group;
    let mut out = vec![0.0; values.len()];
    for (src, dst) in values.chunks_exact(row).zip(out.chunks_exact_mut(row)) {
        for (c, &p) in partner.iter().enumerate() {
            for g in 0..group {
                dst[c * group + g] = sign(c) * src[p * group + g];
            }
        }
    }
    out
}

/// The mirror image of `clip`, named `<name>_mirrored`.
pub fn mirror_clip(clip: &Clip) -> Result<Clip, String> {
    clip.validate().map_err(|e| e.to_string())?;
    let joints = joint_mirror(&clip.joint_names)?;
    let bodies = clip
        .body_names
        .iter()
        .map(|b| partner_index(&clip.body_names, b, "body"))
        .collect::<Result<Vec<_>, _>>()?;
    let partners: Vec<usize> = joints.iter().map(|m| m.partner).collect();
    let sign = |c: usize| f32::from(joints[c].sign);
    let mut out = clip.clone();
    out.name = format!("{}_mirrored", clip.name);
    reflect_positions(&mut out.root_pos);
    reflect_quaternions(&mut out.root_quat);
    out.joint_pos = permute_columns(&clip.joint_pos, &partners, 1, sign);
    out.joint_vel = permute_columns(&clip.joint_vel, &partners, 1, sign);
    out.body_pos = permute_columns(&clip.body_pos, &bodies, 3, |_| 1.0);
    reflect_positions(&mut out.body_pos);
    if let Some(o) = out.object.as_mut() {
        reflect_positions(&mut o.pos);
        reflect_quaternions(&mut o.quat);
    }
    let mut note = "mirrored: world y → −y, left ↔ right, roll and yaw joints negated".to_owned();
    if !out.extras.is_empty() {
        let names: Vec<&str> = out.extras.iter().map(|(k, _)| k.as_str()).collect();
        note.push_str(&format!("; source values dropped: {}", names.join(", ")));
        out.extras.clear();
    }
    out.provenance.adjustments.push(note);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derived::tests::synthetic_clip;
    use physhsi_math::Vec3;

    fn clip() -> Clip {
        synthetic_clip(30, 60.0, Vec3::new(0.3, 0.4, 0.0), Vec3::new(0.0, 0.0, 0.6))
    }

    fn index(c: &Clip, name: &str) -> usize {
        c.joint_names.iter().position(|n| n == name).expect("a G1 joint")
    }

    #[test]
    fn hand_values_of_one_frame() {
        let c = clip();
        let m = mirror_clip(&c).expect("a G1 clip mirrors");
        let j = c.num_joints();
        let at = |c: &Clip, i: usize, n: &str| c.joint_pos[i * j + index(c, n)];
        for i in [0usize, 17] {
            // Pitch-axis joints swap sides unchanged, roll and yaw joints swap and flip.
            assert_eq!(at(&m, i, "left_knee_joint"), at(&c, i, "right_knee_joint"));
            assert_eq!(at(&m, i, "right_hip_pitch_joint"), at(&c, i, "left_hip_pitch_joint"));
            assert_eq!(at(&m, i, "left_hip_roll_joint"), -at(&c, i, "right_hip_roll_joint"));
            assert_eq!(at(&m, i, "right_shoulder_yaw_joint"), -at(&c, i, "left_shoulder_yaw_joint"));
            assert_eq!(at(&m, i, "waist_yaw_joint"), -at(&c, i, "waist_yaw_joint"));
            assert_eq!(at(&m, i, "waist_pitch_joint"), at(&c, i, "waist_pitch_joint"));
            let p = c.root_pos_at(i);
            assert_eq!(m.root_pos_at(i), Vec3::new(p.x, -p.y, p.z));
            // Body 0 is the left palm, body 1 the right one.
            let r = c.body_offset_at(i, 1);
            assert_eq!(m.body_offset_at(i, 0), Vec3::new(r.x, -r.y, r.z));
        }
        assert_eq!(m.name, "synthetic_mirrored");
        m.validate().expect("the mirror is a consistent clip");
    }

    #[test]
    fn the_orientation_is_the_reflected_rotation() {
        let c = clip();
        let m = mirror_clip(&c).expect("mirrors");
        let s = nalgebra::Matrix3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0));
        for i in [0usize, 29] {
            let want = s * c.root_rot_at(i).to_rotation_matrix().matrix() * s;
            let got = *m.root_rot_at(i).to_rotation_matrix().matrix();
            assert!((got - want).norm() < 1e-5, "frame {i}: {got} vs {want}");
        }
    }

    #[test]
    fn mirroring_twice_gives_the_clip_back() {
        let c = clip();
        let twice = mirror_clip(&mirror_clip(&c).expect("once")).expect("twice");
        assert_eq!(twice.joint_pos, c.joint_pos);
        assert_eq!(twice.joint_vel, c.joint_vel);
        assert_eq!(twice.body_pos, c.body_pos);
        assert_eq!(twice.root_pos, c.root_pos);
        assert_eq!(twice.root_quat, c.root_quat);
    }

    #[test]
    fn a_joint_without_a_partner_or_an_axis_is_named() {
        let mut c = clip();
        c.joint_names[0] = "left_tail_joint".into();
        let err = mirror_clip(&c).expect_err("no partner");
        assert!(err.contains("left_tail_joint") && err.contains("right_tail_joint"), "{err}");
        let names = vec!["left_tail_joint".to_owned(), "right_tail_joint".to_owned()];
        let err = joint_mirror(&names).expect_err("no axis in the name");
        assert!(err.contains("left_tail_joint") && err.contains("roll, yaw, pitch"), "{err}");
    }
}
