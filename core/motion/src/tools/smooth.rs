//! Zero-phase smoothing of joint and root trajectories (paper §III-A: "a smoothing filter to
//! suppress retargeting jitter").
//!
//! Filter: a 2nd-order Butterworth low-pass run forward and then backward (filtfilt), with
//! odd-reflection padding at both ends. Chosen because it is the standard for motion-capture
//! trajectories: zero phase (no lag, key frames stay where they are), maximally flat pass band (the
//! motion below the cut-off is kept, not reshaped as a moving average would), a single physical
//! parameter (the cut-off in Hz), and an effective 4th-order roll-off against jitter. Quaternions
//! are sign-aligned frame to frame, filtered per component and re-normalised; joint velocities
//! are recomputed as forward differences × fps (the release's definition).

use crate::clip::Clip;

/// Smoothing parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmoothOptions {
    /// Cut-off frequency in Hz (−6 dB after the forward–backward pass).
    pub cutoff_hz: f32,
    /// Also filter the root position and orientation.
    pub root: bool,
    /// Also filter the body offsets (end effectors) with the same filter.
    pub bodies: bool,
}

impl Default for SmoothOptions {
    fn default() -> Self {
        Self { cutoff_hz: 6.0, root: true, bodies: true }
    }
}

/// Jitter of a trajectory: RMS of the third finite difference × fps³ (jerk), over all channels.
pub fn jitter(values: &[f32], channels: usize, fps: f32) -> f32 {
    let frames = values.len() / channels.max(1);
    if frames < 4 {
        return 0.0;
    }
    let mut acc = 0.0f64;
    let mut n = 0usize;
    for i in 0..frames - 3 {
        for c in 0..channels {
            let v = |k: usize| f64::from(values[(i + k) * channels + c]);
            let d3 = v(3) - 3.0 * v(2) + 3.0 * v(1) - v(0);
            acc += d3 * d3;
            n += 1;
        }
    }
    ((acc / n as f64).sqrt() * f64::from(fps).powi(3)) as f32
}

/// Jitter of a clip's joints and root position, `(joints, root)`, in rad/s³ and m/s³.
pub fn clip_jitter(clip: &Clip) -> (f32, f32) {
    (jitter(&clip.joint_pos, clip.num_joints(), clip.fps), jitter(&clip.root_pos, 3, clip.fps))
}

/// Coefficients (b0, b1, b2, a1, a2) of a 2nd-order Butterworth low-pass (bilinear transform).
fn butterworth2(cutoff_hz: f32, fps: f32) -> [f64; 5] {
    let k = (std::f64::consts::PI * f64::from(cutoff_hz) / f64::from(fps)).tan();
    let q = std::f64::consts::FRAC_1_SQRT_2;
    let norm = 1.0 / (1.0 + k / q + k * k);
    let b0 = k * k * norm;
    [b0, 2.0 * b0, b0, 2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm]
}

fn run_biquad(c: &[f64; 5], x: &mut [f64]) {
    let [b0, b1, b2, a1, a2] = *c;
    // Start in the steady state of the first sample so the padding does not ring.
    let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
    for v in x.iter_mut() {
        let y = b0 * *v + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
        x2 = x1;
        x1 = *v;
        y2 = y1;
        y1 = y;
        *v = y;
    }
}

/// Zero-phase low-pass of one channel.
pub fn filtfilt(signal: &[f32], cutoff_hz: f32, fps: f32) -> Vec<f32> {
    let n = signal.len();
    if n < 3 {
        return signal.to_vec();
    }
    let pad = (3 * (fps / cutoff_hz).ceil() as usize).min(n - 1);
    let (first, last) = (f64::from(signal[0]), f64::from(signal[n - 1]));
    let mut x: Vec<f64> = Vec::with_capacity(n + 2 * pad);
    x.extend((1..=pad).rev().map(|k| 2.0 * first - f64::from(signal[k])));
    x.extend(signal.iter().map(|&v| f64::from(v)));
    x.extend((1..=pad).map(|k| 2.0 * last - f64::from(signal[n - 1 - k])));
    let c = butterworth2(cutoff_hz, fps);
    run_biquad(&c, &mut x);
    x.reverse();
    run_biquad(&c, &mut x);
    x.reverse();
    x[pad..pad + n].iter().map(|&v| v as f32).collect()
}

fn filter_channels(values: &mut [f32], channels: usize, cutoff: f32, fps: f32) {
    let frames = values.len() / channels;
    for c in 0..channels {
        let col: Vec<f32> = (0..frames).map(|i| values[i * channels + c]).collect();
        for (i, v) in filtfilt(&col, cutoff, fps).into_iter().enumerate() {
            values[i * channels + c] = v;
        }
    }
}

/// Smooths a clip in place and returns the jitter `(joints, root)` before and after.
pub fn smooth_clip(clip: &mut Clip, opts: &SmoothOptions) -> Result<[(f32, f32); 2], String> {
    if !(opts.cutoff_hz > 0.0 && opts.cutoff_hz < clip.fps / 2.0) {
        return Err(format!(
            "cut-off {} Hz must lie in (0, {} Hz) (the Nyquist rate)",
            opts.cutoff_hz,
            clip.fps / 2.0
        ));
    }
    let before = clip_jitter(clip);
    let (fc, fps, j) = (opts.cutoff_hz, clip.fps, clip.num_joints());
    filter_channels(&mut clip.joint_pos, j, fc, fps);
    filter_channels(&mut clip.base_height, 1, fc, fps);
    if opts.root {
        filter_channels(&mut clip.root_pos, 3, fc, fps);
        align_quaternion_signs(&mut clip.root_quat);
        filter_channels(&mut clip.root_quat, 4, fc, fps);
        for q in clip.root_quat.chunks_exact_mut(4) {
            let n = q.iter().map(|x| x * x).sum::<f32>().sqrt();
            q.iter_mut().for_each(|x| *x /= n);
        }
    }
    if opts.bodies {
        filter_channels(&mut clip.body_pos, 3 * clip.body_names.len(), fc, fps);
    }
    clip.recompute_joint_velocities();
    clip.provenance.adjustments.push(format!(
        "smoothed: Butterworth-2 filtfilt at {fc} Hz (root {}, bodies {}); joint_vel = forward difference",
        opts.root, opts.bodies
    ));
    Ok([before, clip_jitter(clip)])
}

/// Flips quaternions so consecutive ones lie in the same hemisphere.
pub fn align_quaternion_signs(quats: &mut [f32]) {
    for i in 1..quats.len() / 4 {
        let dot: f32 = (0..4).map(|k| quats[4 * i + k] * quats[4 * (i - 1) + k]).sum();
        if dot < 0.0 {
            quats[4 * i..4 * i + 4].iter_mut().for_each(|x| *x = -*x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derived::tests::synthetic_clip;
    use physhsi_math::Vec3;
    use rand::{Rng, SeedableRng};

    fn sine(n: usize, fps: f32, hz: f32) -> Vec<f32> {
        (0..n).map(|i| (std::f32::consts::TAU * hz * i as f32 / fps).sin()).collect()
    }

    #[test]
    fn filtfilt_keeps_slow_motion_in_phase_and_kills_fast_jitter() {
        let fps = 60.0;
        let slow = sine(600, fps, 1.0);
        let out = filtfilt(&slow, 6.0, fps);
        let err = slow.iter().zip(&out).skip(30).take(540).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(err < 0.01, "1 Hz motion changed by {err}");
        // Zero phase: the peaks stay on the same frames.
        let argmax = |v: &[f32]| (60..120).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        assert_eq!(argmax(&slow), argmax(&out));
        let fast = sine(600, fps, 20.0);
        let damped = filtfilt(&fast, 6.0, fps);
        let amp = damped.iter().skip(30).take(540).map(|v| v.abs()).fold(0.0, f32::max);
        assert!(amp < 0.02, "20 Hz amplitude after filtering {amp}");
    }

    #[test]
    fn smoothing_lowers_jitter_of_a_noisy_clip() {
        let mut clip = synthetic_clip(300, 60.0, Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.2));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        clip.joint_pos.iter_mut().for_each(|q| *q += rng.random_range(-0.01..0.01));
        clip.root_pos.iter_mut().for_each(|p| *p += rng.random_range(-0.005..0.005));
        let [(jb, rb), (ja, ra)] = smooth_clip(&mut clip, &SmoothOptions::default()).expect("valid cut-off");
        assert!(ja < 0.1 * jb, "joint jitter {jb} → {ja}");
        assert!(ra < 0.1 * rb, "root jitter {rb} → {ra}");
        clip.validate().expect("still a valid clip");
        let e = smooth_clip(&mut clip, &SmoothOptions { cutoff_hz: 40.0, ..SmoothOptions::default() })
            .unwrap_err();
        assert!(e.contains("Nyquist"), "{e}");
    }
}
