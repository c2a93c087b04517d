//! Object annotation from contact key frames (paper §III-A): between pick-up φ1 and placement φ2
//! the object sits at the midpoint of the two hands with the orientation of the base heading;
//! before φ1 and after φ2 it stays fixed at its pose at the respective key frame.

use physhsi_math::{heading, quat_to_xyzw};

use crate::clip::{Clip, KeyFrame, ObjectKind, ObjectTrack};
use crate::objects::yaw_quat;

/// Name of the pick-up key frame (φ1).
pub const PICK_UP: &str = "pick_up";
/// Name of the placement key frame (φ2).
pub const PLACE: &str = "place";

/// Annotates `clip` with a box track from key frames `phi1` ≤ `phi2`; writes the two key frames.
pub fn annotate_object(
    clip: &mut Clip,
    phi1: usize,
    phi2: usize,
    size: Option<[f32; 3]>,
) -> Result<(), String> {
    let t = clip.frames();
    if phi1 > phi2 || phi2 >= t {
        return Err(format!(
            "key frames φ1 = {phi1}, φ2 = {phi2} must satisfy φ1 ≤ φ2 < {t} (the clip's frames)"
        ));
    }
    let hand = |name: &str| {
        clip.body_index(name).ok_or(format!("clip has no body {name:?} (bodies: {:?})", clip.body_names))
    };
    let (l, r) = (hand("left_palm_link")?, hand("right_palm_link")?);
    let mut pos = Vec::with_capacity(3 * t);
    let mut quat = Vec::with_capacity(4 * t);
    for i in 0..t {
        let k = i.clamp(phi1, phi2);
        let root = clip.root_pos_at(k);
        let mid = root + (clip.body_offset_at(k, l) + clip.body_offset_at(k, r)) * 0.5;
        pos.extend([mid.x, mid.y, mid.z]);
        quat.extend(quat_to_xyzw(&yaw_quat(heading(&clip.root_rot_at(k)))));
    }
    clip.object = Some(ObjectTrack {
        kind: ObjectKind::Box,
        pos,
        quat,
        size,
        rule: "hands_midpoint_between_key_frames".into(),
    });
    clip.key_frames.retain(|k| k.name != PICK_UP && k.name != PLACE);
    clip.key_frames.push(KeyFrame { name: PICK_UP.into(), frame: phi1 });
    clip.key_frames.push(KeyFrame { name: PLACE.into(), frame: phi2 });
    clip.key_frames.sort_by_key(|k| k.frame);
    clip.provenance
        .adjustments
        .push(format!("object annotated: hands midpoint between φ1 = {phi1} and φ2 = {phi2}, base heading"));
    Ok(())
}

/// Splits a clip into the stages `pickUp` = [0, φ1], `carryWith` = [φ1, φ2] and `putDown` =
/// [φ2, end] (inclusive; each stage is widened by `margin` frames on both sides where the clip
/// allows, so the stages overlap and a window can straddle a transition). Key frames are
/// re-indexed into each part; parts keep the object track.
pub fn split_stages(clip: &Clip, margin: usize) -> Result<Vec<Clip>, String> {
    let (Some(phi1), Some(phi2)) = (clip.key_frame(PICK_UP), clip.key_frame(PLACE)) else {
        return Err(format!(
            "clip {} lacks the {PICK_UP:?} and {PLACE:?} key frames (run annotate first)",
            clip.name
        ));
    };
    let last = clip.frames() - 1;
    let stages = [("pickUp", 0, phi1), ("carryWith", phi1, phi2), ("putDown", phi2, last)];
    stages
        .iter()
        .map(|&(stage, a, b)| {
            let (a, b) = (a.saturating_sub(margin), (b + margin).min(last));
            if b <= a {
                return Err(format!("stage {stage} of clip {} is empty ([{a}, {b}])", clip.name));
            }
            let mut part = slice_frames(clip, a, b);
            part.name = format!("{}_{stage}", clip.name);
            part.stage = Some(stage.into());
            part.provenance
                .adjustments
                .push(format!("split: stage {stage} = frames [{a}, {b}] of {}", clip.name));
            Ok(part)
        })
        .collect()
}

/// Frames `a..=b` of a clip as a new clip.
pub fn slice_frames(clip: &Clip, a: usize, b: usize) -> Clip {
    let j = clip.num_joints();
    let nb = clip.body_names.len();
    let rows = |v: &[f32], w: usize| v[a * w..(b + 1) * w].to_vec();
    let mut out = clip.clone();
    out.root_pos = rows(&clip.root_pos, 3);
    out.root_quat = rows(&clip.root_quat, 4);
    out.base_height = rows(&clip.base_height, 1);
    out.joint_pos = rows(&clip.joint_pos, j);
    out.joint_vel = rows(&clip.joint_vel, j);
    out.body_pos = rows(&clip.body_pos, 3 * nb);
    if let (Some(o), Some(src)) = (out.object.as_mut(), clip.object.as_ref()) {
        o.pos = rows(&src.pos, 3);
        o.quat = rows(&src.quat, 4);
    }
    out.key_frames = clip
        .key_frames
        .iter()
        .filter(|k| (a..=b).contains(&k.frame))
        .map(|k| KeyFrame { name: k.name.clone(), frame: k.frame - a })
        .collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derived::tests::synthetic_clip;
    use physhsi_math::Vec3;

    #[test]
    fn annotation_rule_on_a_synthetic_clip() {
        let mut clip = synthetic_clip(100, 60.0, Vec3::new(0.6, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5));
        annotate_object(&mut clip, 20, 70, Some([0.3, 0.3, 0.25])).expect("valid key frames");
        let mid =
            |i: usize| clip.root_pos_at(i) + (clip.body_offset_at(i, 0) + clip.body_offset_at(i, 1)) * 0.5;
        let (p, _) = clip.object_pose_at(40).expect("object");
        assert!((p - mid(40)).norm() < 1e-6, "between φ1 and φ2: the hands' midpoint");
        for i in [0usize, 10, 20] {
            let (p, _) = clip.object_pose_at(i).expect("object");
            assert!((p - mid(20)).norm() < 1e-6, "before φ1: fixed at the φ1 pose (frame {i})");
        }
        for i in [70usize, 85, 99] {
            let (p, _) = clip.object_pose_at(i).expect("object");
            assert!((p - mid(70)).norm() < 1e-6, "after φ2: fixed at the φ2 pose (frame {i})");
        }
        // Orientation: the base heading, pure yaw.
        let (_, q40) = clip.object_pose_at(40).expect("object");
        assert!((heading(&q40) - heading(&clip.root_rot_at(40))).abs() < 1e-5);
        let up = q40 * Vec3::z();
        assert!((up - Vec3::z()).norm() < 1e-5, "upright");
        assert_eq!(clip.key_frame(PICK_UP), Some(20));
        assert!(annotate_object(&mut clip, 80, 70, None).is_err());
    }

    #[test]
    fn split_at_key_frames() {
        let mut clip = synthetic_clip(100, 60.0, Vec3::new(0.6, 0.0, 0.0), Vec3::zeros());
        assert!(split_stages(&clip, 0).is_err(), "needs the key frames");
        annotate_object(&mut clip, 20, 70, None).expect("valid");
        let parts = split_stages(&clip, 0).expect("splits");
        let frames: Vec<usize> = parts.iter().map(Clip::frames).collect();
        assert_eq!(frames, [21, 51, 30]);
        assert_eq!(parts[1].stage.as_deref(), Some("carryWith"));
        assert_eq!(parts[1].key_frame(PICK_UP), Some(0));
        assert_eq!(parts[1].key_frame(PLACE), Some(50));
        assert_eq!(parts[2].root_pos_at(0), clip.root_pos_at(70));
        parts.iter().for_each(|p| p.validate().expect("valid part"));
        let wide = split_stages(&clip, 5).expect("splits");
        assert_eq!(wide.iter().map(Clip::frames).collect::<Vec<_>>(), [26, 61, 35]);
    }
}
