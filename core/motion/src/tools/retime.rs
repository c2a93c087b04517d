//! Time-scaling a clip: the same motion played `speed` times as fast (speed 1.25: a quicker
//! gait, 0.8: a slower one), at the clip's own frame rate, so it can join a library as it is.
//!
//! Frame k of the result is the source at time k·speed / fps (linear for positions, the chosen
//! interpolation for orientations, by the one routine behind every rate conversion,
//! [`crate::sample::resample`]); joint velocities are recomputed as forward differences × fps
//! (the release's definition), so they scale with the speed; key frames move to the nearest new
//! frame.

use crate::clip::Clip;
use crate::interp::QuatInterp;
use crate::sample::resample;

/// The fastest and slowest accepted speeds: beyond them the motion's contacts and dynamics
/// are no longer those of the original performance.
pub const SPEED_RANGE: (f32, f32) = (0.25, 4.0);

/// `clip` played `speed` times as fast, named `<name>_x<speed>`.
pub fn retime_clip(clip: &Clip, speed: f32, mode: QuatInterp) -> Result<Clip, String> {
    clip.validate().map_err(|e| e.to_string())?;
    let (lo, hi) = SPEED_RANGE;
    if !(speed.is_finite() && (lo..=hi).contains(&speed)) {
        return Err(format!("speed {speed} is outside [{lo}, {hi}] (1 plays the clip as recorded)"));
    }
    let played = Clip { fps: clip.fps * speed, ..clip.clone() };
    let mut out = resample(&played, clip.fps, mode)?;
    out.recompute_joint_velocities();
    out.name = format!("{}_x{speed}", clip.name);
    out.provenance.adjustments.pop();
    out.provenance.adjustments.push(format!(
        "retimed: played ×{speed} ({} → {} frames at {} Hz, {mode:?}); joint_vel = forward difference",
        clip.frames(),
        out.frames(),
        clip.fps
    ));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::KeyFrame;
    use crate::derived::tests::synthetic_clip;
    use physhsi_math::Vec3;

    #[test]
    fn a_faster_clip_covers_the_same_path_in_less_time() {
        // The pelvis moves 0.6 m/s along x for 2 s (121 frames at 60 Hz).
        let mut c = synthetic_clip(121, 60.0, Vec3::new(0.6, 0.0, 0.0), Vec3::zeros());
        c.key_frames.push(KeyFrame { name: "contact".into(), frame: 90 });
        let fast = retime_clip(&c, 1.5, QuatInterp::Slerp).expect("a valid speed");
        // 2 s / 1.5 = 1.333 s: frames 0..=80.
        assert_eq!((fast.frames(), fast.fps), (81, 60.0));
        for k in [0usize, 1, 40, 80] {
            let want = 0.6 * 1.5 * k as f32 / 60.0;
            assert!(
                (fast.root_pos[3 * k] - want).abs() < 1e-5,
                "frame {k}: {} vs {want}",
                fast.root_pos[3 * k]
            );
        }
        assert!((fast.root_pos_at(80) - c.root_pos_at(120)).norm() < 1e-5, "same end point");
        assert_eq!(fast.key_frame("contact"), Some(60), "90 / 1.5");
        // q_j(t) = 0.1·j·sin(t) played 1.5× as fast: q̇ ≈ 1.5 · 0.1·j·cos(1.5 t).
        let j = fast.num_joints();
        let t = 40.0 / 60.0;
        let want = 1.5 * 0.1 * 5.0 * (1.5f32 * t).cos();
        assert!((fast.joint_vel[40 * j + 5] - want).abs() < 0.01, "{} vs {want}", fast.joint_vel[40 * j + 5]);
        assert_eq!(fast.name, "synthetic_x1.5");
        assert!(fast.provenance.adjustments.last().is_some_and(|a| a.starts_with("retimed: played ×1.5")));
        fast.validate().expect("consistent");
    }

    #[test]
    fn speeds_outside_the_range_are_refused() {
        let c = synthetic_clip(10, 60.0, Vec3::zeros(), Vec3::zeros());
        for bad in [0.0, -1.0, 0.1, 5.0, f32::NAN] {
            let err = retime_clip(&c, bad, QuatInterp::Slerp).expect_err("refused");
            assert!(err.contains("outside [0.25, 4]"), "{err}");
        }
    }
}
