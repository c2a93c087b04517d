//! The simulated odometry: exact when the noise is zero, drift growing as σ√t, latency, seeding.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, pose_from, position_error, relative};
use physhsi_sensors::odometry::{DriftingOdometry, OdometryNoise};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A robot walking a 1 m-radius circle at 0.5 m/s, starting at (2, 1) heading 30°.
fn truth(t: f64) -> Pose {
    let a = 0.5 * t as f32;
    let start = pose_from(
        Vector3::new(2.0, 1.0, 0.75),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 30f32.to_radians()),
    );
    start
        * pose_from(
            Vector3::new(a.sin(), 1.0 - a.cos(), 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
        )
}

fn run(noise: OdometryNoise, seed: u64, until: f64) -> Vec<(f64, OdometrySample)> {
    let rng = ChaCha8Rng::seed_from_u64(seed);
    let mut odo = DriftingOdometry::new(noise, &truth(0.0), 0.0, rng).unwrap();
    let mut out = Vec::new();
    for step in 0..=(until / 0.02).round() as usize {
        let t = step as f64 * 0.02;
        for s in odo.step(t, &truth(t)).unwrap() {
            out.push((t, s));
        }
    }
    out
}

#[test]
fn zero_noise_reports_the_true_motion_in_the_start_frame() {
    for (_, s) in run(OdometryNoise::exact(10.0), 0, 5.0) {
        let want = relative(&truth(0.0), &truth(s.stamp));
        assert!(position_error(&s.pose, &want) < 1e-4, "t = {}", s.stamp);
        assert!(s.pose.rotation.angle_to(&want.rotation) < 1e-4);
    }
}

#[test]
fn samples_come_at_the_rate_and_after_the_latency() {
    let noise = OdometryNoise { latency_s: 0.05, ..OdometryNoise::default() };
    let out = run(noise, 0, 2.0);
    // 10 Hz over 2 s: samples at 0.0 … 1.9 released by 2.0 (1.9 + 0.05 < 2.0; 2.0 is in flight).
    assert_eq!(out.len(), 20, "{:?}", out.iter().map(|(_, s)| s.stamp).collect::<Vec<_>>());
    for (released, s) in &out {
        assert!(released - s.stamp >= 0.05 - 1e-9 && released - s.stamp < 0.05 + 0.02 + 1e-9);
    }
    for w in out.windows(2) {
        assert!((w[1].1.stamp - w[0].1.stamp - 0.1).abs() < 1e-6);
    }
}

#[test]
fn drift_grows_like_a_random_walk_with_the_configured_rates() {
    let noise = OdometryNoise {
        latency_s: 0.0,
        position_walk: 0.02,
        vertical_walk: 0.0,
        yaw_walk: 0.0,
        rate_hz: 10.0,
    };
    // Without yaw drift the body-frame increments rotate but keep their variance: after T
    // seconds each horizontal axis has σ√T, so E‖e_xy‖² = 2σ²T.
    let horizon = 8.0;
    let trials = 200;
    let mut sq = 0.0f64;
    for seed in 0..trials {
        let (_, last) = *run(noise, seed, horizon).last().unwrap();
        let want = relative(&truth(0.0), &truth(last.stamp));
        let e = (last.pose.translation.vector - want.translation.vector).xy().norm() as f64;
        sq += e * e;
    }
    let measured = (sq / trials as f64).sqrt();
    let expected = (2.0 * 0.02f64.powi(2) * horizon).sqrt();
    assert!((measured / expected - 1.0).abs() < 0.15, "RMS drift {measured} m vs {expected} m");
}

#[test]
fn same_seed_same_drift_other_seed_other_drift() {
    let a = run(OdometryNoise::default(), 3, 3.0);
    let b = run(OdometryNoise::default(), 3, 3.0);
    let c = run(OdometryNoise::default(), 4, 3.0);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn bad_settings_and_inputs_are_rejected() {
    let rng = || ChaCha8Rng::seed_from_u64(0);
    let bad = OdometryNoise { rate_hz: 0.0, ..OdometryNoise::default() };
    let err = DriftingOdometry::new(bad, &Pose::identity(), 0.0, rng()).unwrap_err();
    assert!(err.to_string().contains("rate_hz"), "{err}");
    let bad = OdometryNoise { yaw_walk: f32::NAN, ..OdometryNoise::default() };
    assert!(DriftingOdometry::new(bad, &Pose::identity(), 0.0, rng()).is_err());
    let mut odo = DriftingOdometry::new(OdometryNoise::default(), &Pose::identity(), 0.0, rng()).unwrap();
    let nan = pose_from(Vector3::new(f32::NAN, 0.0, 0.0), UnitQuaternion::identity());
    assert!(odo.step(0.0, &nan).unwrap_err().to_string().contains("true base pose"));
    odo.step(0.5, &Pose::identity()).unwrap();
    assert!(odo.step(0.2, &Pose::identity()).is_err());
}
