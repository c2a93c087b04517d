//! Reading a clip at a fractional frame index: the one interpolation routine behind library
//! states and rate conversion.

use physhsi_math::{Quat, Vec3, quat_to_xyzw};

use crate::clip::Clip;
use crate::interp::{QuatInterp, interp_quat, lerp, lerp_slice};

/// A clip's stored quantities interpolated at a fractional frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSample {
    /// The fractional frame index actually used (clamped to the clip).
    pub frame: f32,
    /// Pelvis world position.
    pub root_pos: Vec3,
    /// Pelvis world orientation.
    pub root_rot: Quat,
    /// Base height.
    pub base_height: f32,
    /// Joint positions.
    pub joint_pos: Vec<f32>,
    /// Joint velocities.
    pub joint_vel: Vec<f32>,
    /// Body offsets from the pelvis (world axes), one per clip body.
    pub body_offsets: Vec<Vec3>,
    /// Object pose, if any.
    pub object: Option<(Vec3, Quat)>,
}

/// The two neighbouring frames and the blend factor of fractional frame `f` (clamped).
pub fn bracket(frames: usize, f: f32) -> (usize, usize, f32) {
    let last = frames.saturating_sub(1);
    let f = if f.is_finite() { f.clamp(0.0, last as f32) } else { 0.0 };
    let i0 = (f.floor() as usize).min(last);
    let i1 = (i0 + 1).min(last);
    (i0, i1, f - i0 as f32)
}

/// Interpolates every stored quantity of `clip` at fractional frame `f` (linear for vectors,
/// `mode` for orientations).
pub fn sample_frame(clip: &Clip, f: f32, mode: QuatInterp) -> FrameSample {
    let (i0, i1, a) = bracket(clip.frames(), f);
    let lerp3 = |p: Vec3, q: Vec3| p + (q - p) * a;
    let j = clip.num_joints();
    let mut joint_pos = vec![0.0; j];
    lerp_slice(clip.joint_pos_at(i0), clip.joint_pos_at(i1), a, &mut joint_pos);
    let mut joint_vel = vec![0.0; j];
    lerp_slice(clip.joint_vel_at(i0), clip.joint_vel_at(i1), a, &mut joint_vel);
    FrameSample {
        frame: i0 as f32 + a,
        root_pos: lerp3(clip.root_pos_at(i0), clip.root_pos_at(i1)),
        root_rot: interp_quat(&clip.root_rot_at(i0), &clip.root_rot_at(i1), a, mode),
        base_height: lerp(clip.base_height[i0], clip.base_height[i1], a),
        joint_pos,
        joint_vel,
        body_offsets: (0..clip.body_names.len())
            .map(|b| lerp3(clip.body_offset_at(i0, b), clip.body_offset_at(i1, b)))
            .collect(),
        object: clip
            .object_pose_at(i0)
            .zip(clip.object_pose_at(i1))
            .map(|((p0, q0), (p1, q1))| (lerp3(p0, p1), interp_quat(&q0, &q1, a, mode))),
    }
}

/// Converts a clip to another frame rate (e.g. the data's 60 Hz to the 50 Hz policy rate): frame
/// k of the result is the source interpolated at time k / `fps`, for every k with
/// k / `fps` ≤ the source duration. Key frames map to the nearest new frame.
pub fn resample(clip: &Clip, fps: f32, mode: QuatInterp) -> Result<Clip, String> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!("target frame rate {fps} Hz is not positive"));
    }
    let n = (clip.duration() * fps + 1e-4).floor() as usize + 1;
    let mut out = Clip {
        fps,
        root_pos: Vec::with_capacity(3 * n),
        root_quat: Vec::with_capacity(4 * n),
        base_height: Vec::with_capacity(n),
        joint_pos: Vec::with_capacity(clip.num_joints() * n),
        joint_vel: Vec::with_capacity(clip.num_joints() * n),
        body_pos: Vec::with_capacity(3 * clip.body_names.len() * n),
        ..clip.clone()
    };
    let mut object_pos = Vec::new();
    let mut object_quat = Vec::new();
    for k in 0..n {
        let s = sample_frame(clip, k as f32 * clip.fps / fps, mode);
        out.root_pos.extend([s.root_pos.x, s.root_pos.y, s.root_pos.z]);
        out.root_quat.extend(quat_to_xyzw(&s.root_rot));
        out.base_height.push(s.base_height);
        out.joint_pos.extend(&s.joint_pos);
        out.joint_vel.extend(&s.joint_vel);
        out.body_pos.extend(s.body_offsets.iter().flat_map(|b| [b.x, b.y, b.z]));
        if let Some((p, q)) = s.object {
            object_pos.extend([p.x, p.y, p.z]);
            object_quat.extend(quat_to_xyzw(&q));
        }
    }
    if let Some(o) = out.object.as_mut() {
        o.pos = object_pos;
        o.quat = object_quat;
    }
    for k in &mut out.key_frames {
        k.frame = ((k.frame as f32 * fps / clip.fps).round() as usize).min(n - 1);
    }
    out.provenance.adjustments.push(format!("resampled {} Hz → {fps} Hz ({mode:?})", clip.fps));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derived::tests::synthetic_clip;

    #[test]
    fn sixty_to_fifty_hz_hand_values() {
        // Root x moves 1 cm per 60 Hz frame; frame k at 50 Hz is at source frame 1.2·k.
        let mut clip = synthetic_clip(61, 60.0, Vec3::new(0.6, 0.0, 0.0), Vec3::zeros());
        for i in 0..61 {
            clip.base_height[i] = i as f32;
        }
        let r = resample(&clip, 50.0, QuatInterp::Slerp).expect("valid rate");
        assert_eq!(r.frames(), 51, "1 s at 50 Hz has 51 frames");
        assert_eq!(r.fps, 50.0);
        for k in [0usize, 1, 2, 7, 50] {
            assert!((r.base_height[k] - 1.2 * k as f32).abs() < 1e-4, "frame {k}: {}", r.base_height[k]);
            assert!((r.root_pos[3 * k] - 0.012 * k as f32).abs() < 1e-5, "frame {k}");
        }
        // Frame 1 = source frame 1.2: joint j = 0.8·q(1/60) + 0.2·q(2/60).
        let q1 = 0.1 * 5.0 * (1.0f32 / 60.0).sin();
        let q2 = 0.1 * 5.0 * (2.0f32 / 60.0).sin();
        assert!((r.joint_pos_at(1)[5] - (0.8 * q1 + 0.2 * q2)).abs() < 1e-6);
        r.validate().expect("resampled clip is consistent");
    }

    #[test]
    fn bracket_clamps() {
        assert_eq!(bracket(10, -3.0), (0, 1, 0.0));
        assert_eq!(bracket(10, 20.0), (9, 9, 0.0));
        assert_eq!(bracket(10, f32::NAN), (0, 1, 0.0));
        let (i0, i1, a) = bracket(10, 2.25);
        assert_eq!((i0, i1), (2, 3));
        assert!((a - 0.25).abs() < 1e-6);
    }
}
