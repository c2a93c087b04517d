//! Derived per-frame quantities of a clip: world linear and angular velocity of the pelvis by
//! forward differences (the last frame repeats the previous value), as the release does.

use physhsi_math::{Quat, Vec3, euler_xyz};

use crate::clip::Clip;

/// How the pelvis angular velocity is derived from the orientation track.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum AngVelMethod {
    /// From quaternion differences: ω = log(q[i+1]·q[i]⁻¹)·fps, the exact world angular
    /// velocity of a constant-rate rotation between frames (default).
    #[default]
    QuatDiff,
    /// The release's shortcut (`profile = "official"`): forward differences of the unwrapped
    /// Euler xyz angles × fps, treated as a world angular velocity — only approximately right.
    EulerRate,
}

/// Forward-difference world linear velocity of the pelvis, one per frame.
pub fn linear_velocity(clip: &Clip) -> Vec<Vec3> {
    let t = clip.frames();
    let mut v: Vec<Vec3> = (0..t.saturating_sub(1))
        .map(|i| (clip.root_pos_at(i + 1) - clip.root_pos_at(i)) * clip.fps)
        .collect();
    repeat_last(&mut v, t);
    v
}

/// World angular velocity of the pelvis, one per frame.
pub fn angular_velocity(clip: &Clip, method: AngVelMethod) -> Vec<Vec3> {
    let t = clip.frames();
    let rots: Vec<Quat> = (0..t).map(|i| clip.root_rot_at(i)).collect();
    let mut w: Vec<Vec3> = match method {
        AngVelMethod::QuatDiff => {
            rots.windows(2).map(|p| (p[1] * p[0].inverse()).scaled_axis() * clip.fps).collect()
        }
        AngVelMethod::EulerRate => {
            let eul: Vec<[f32; 3]> = rots
                .iter()
                .map(|q| {
                    let (r, p, y) = euler_xyz(q);
                    [r, p, y]
                })
                .collect();
            let unwrapped = unwrap_columns(&eul);
            unwrapped
                .windows(2)
                .map(|p| Vec3::new(p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]) * clip.fps)
                .collect()
        }
    };
    repeat_last(&mut w, t);
    w
}

fn repeat_last(v: &mut Vec<Vec3>, t: usize) {
    let last = v.last().copied().unwrap_or_else(Vec3::zeros);
    v.resize(t, last);
}

/// `np.unwrap` along time for each of the three columns (jumps > π are removed).
fn unwrap_columns(a: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let tau = std::f32::consts::TAU;
    let mut out = a.to_vec();
    for c in 0..3 {
        let mut offset = 0.0;
        for i in 1..a.len() {
            let d = a[i][c] - a[i - 1][c];
            if d > std::f32::consts::PI {
                offset -= tau;
            } else if d < -std::f32::consts::PI {
                offset += tau;
            }
            out[i][c] = a[i][c] + offset;
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::clip::Provenance;
    use crate::joints::{DATA_BODY_NAMES, NUM_JOINTS, g1_joint_names};
    use physhsi_math::quat_to_xyzw;

    /// A synthetic clip: pelvis moving along `vel` and rotating with world angular velocity
    /// `omega` (constant), joints following `q_j(t) = 0.1·j·sin(t)`.
    pub(crate) fn synthetic_clip(frames: usize, fps: f32, vel: Vec3, omega: Vec3) -> Clip {
        let q0 = Quat::from_euler_angles(0.1, -0.2, 0.3);
        let mut root_pos = Vec::new();
        let mut root_quat = Vec::new();
        let mut joint_pos = Vec::new();
        let mut joint_vel = Vec::new();
        let mut body_pos = Vec::new();
        for i in 0..frames {
            let t = i as f32 / fps;
            let p = Vec3::new(0.0, 0.0, 0.75) + vel * t;
            root_pos.extend([p.x, p.y, p.z]);
            let q = Quat::from_scaled_axis(omega * t) * q0;
            root_quat.extend(quat_to_xyzw(&q));
            for j in 0..NUM_JOINTS {
                joint_pos.push(0.1 * j as f32 * t.sin());
                joint_vel.push(0.1 * j as f32 * t.cos());
            }
            for b in 0..DATA_BODY_NAMES.len() {
                let off = if b == 5 {
                    Vec3::zeros()
                } else {
                    q * Vec3::new(0.1 * b as f32, 0.2, -0.3 - 0.1 * (b % 2) as f32)
                };
                body_pos.extend([off.x, off.y, off.z]);
            }
        }
        Clip {
            name: "synthetic".into(),
            fps,
            joint_names: g1_joint_names(),
            body_names: DATA_BODY_NAMES.iter().map(|s| (*s).to_owned()).collect(),
            root_pos,
            root_quat,
            base_height: vec![0.7; frames],
            joint_pos,
            joint_vel,
            body_pos,
            object: None,
            skill: Some("loco".into()),
            stage: None,
            key_frames: Vec::new(),
            provenance: Provenance::default(),
            extras: Vec::new(),
        }
    }

    #[test]
    fn linear_velocity_matches_the_motion() {
        let v = Vec3::new(0.5, -0.2, 0.1);
        let clip = synthetic_clip(20, 60.0, v, Vec3::zeros());
        for (i, lv) in linear_velocity(&clip).iter().enumerate() {
            assert!((lv - v).norm() < 1e-3, "frame {i}: {lv:?}");
        }
    }

    #[test]
    fn quaternion_difference_recovers_a_constant_angular_velocity() {
        let omega = Vec3::new(0.3, -0.5, 1.2);
        let clip = synthetic_clip(30, 60.0, Vec3::zeros(), omega);
        let w = angular_velocity(&clip, AngVelMethod::QuatDiff);
        assert_eq!(w.len(), 30);
        for (i, wi) in w.iter().enumerate() {
            assert!((wi - omega).norm() < 2e-3, "frame {i}: {wi:?}");
        }
        // The Euler-rate shortcut is not the angular velocity once roll/pitch are non-zero.
        let e = angular_velocity(&clip, AngVelMethod::EulerRate);
        assert!((e[5] - omega).norm() > 0.05, "euler rate {:?}", e[5]);
    }

    #[test]
    fn euler_rate_equals_yaw_rate_for_pure_yaw_and_unwraps() {
        let mut clip = synthetic_clip(200, 60.0, Vec3::zeros(), Vec3::new(0.0, 0.0, 3.0));
        // Pure yaw from identity: Euler rates are exact; yaw crosses ±π and must be unwrapped.
        for i in 0..clip.frames() {
            let q = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), 3.0 * i as f32 / 60.0);
            clip.root_quat[4 * i..4 * i + 4].copy_from_slice(&quat_to_xyzw(&q));
        }
        for w in angular_velocity(&clip, AngVelMethod::EulerRate) {
            assert!((w - Vec3::new(0.0, 0.0, 3.0)).norm() < 2e-3, "{w:?}");
        }
    }
}
