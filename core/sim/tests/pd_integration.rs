//! The implicit integration of the PD law (`sim.pd_integration = "implicit"`): it must be the
//! same law as the release's explicit one (same targets, gains, gravity sag), only integrated
//! at the end of each substep, and so more accurate than the explicit law at a coarse step.

use physhsi_math::{Quat, Vec3};
use physhsi_sim::{DefaultPose, G1Model, ModelOptions, NUM_JOINTS, PdIntegration, SimConfig, World};
use std::sync::Arc;

fn model() -> Option<Arc<G1Model>> {
    let assets = physhsi_assets::for_test(module_path!())?;
    // Self-collision off: the tests are about the actuator, and arm motions touch the torso.
    Some(G1Model::load(&assets, &ModelOptions { self_collision: false }).unwrap())
}

/// A world with the pelvis fixed 1.5 m up at the default pose, stepping at `dt` with `pd`.
fn hanging(m: &Arc<G1Model>, dt: f32, pd: PdIntegration) -> World {
    let decimation = (0.02 / dt).round() as usize;
    let cfg = SimConfig { dt, decimation, pd_integration: pd, ..SimConfig::default() };
    let mut w = World::new(m.clone(), &cfg).unwrap();
    w.write_robot_state(&physhsi_sim::RobotStateWrite {
        root_pos: Vec3::new(0.0, 0.0, 1.5),
        root_rot: Quat::identity(),
        lin_vel: Vec3::zeros(),
        ang_vel: Vec3::zeros(),
        q: m.default_pose(DefaultPose::Standing),
        qd: [0.0; NUM_JOINTS],
    })
    .unwrap();
    w.set_root_fixed(true);
    w.reset_delay_buffer();
    w
}

/// The joint trajectory (one pose per 50 Hz control step) under a 1 Hz, 0.1 rad sine of every
/// joint's PD target for 2 s.
fn sine_tracking(w: &mut World) -> Vec<[f32; NUM_JOINTS]> {
    let scale = w.config().action_scale;
    (1..=100)
        .map(|k| {
            let t = k as f32 * 0.02;
            let a = (std::f32::consts::TAU * t).sin() * 0.1 / scale;
            let phase: [f32; NUM_JOINTS] = std::array::from_fn(|j| a * if j % 2 == 0 { 1.0 } else { -1.0 });
            assert!(w.step(&phase).is_ok());
            w.robot().q
        })
        .collect()
}

fn rms_difference(a: &[[f32; NUM_JOINTS]], b: &[[f32; NUM_JOINTS]]) -> f32 {
    let n = (a.len() * NUM_JOINTS) as f32;
    let sq: f32 = a.iter().zip(b).flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).powi(2))).sum();
    (sq / n).sqrt()
}

/// Tracking in the air, against the release's law at a 1 ms step (the continuous law): at the
/// release's 5 ms step the implicit law is as close as the explicit one (both < 3 mrad RMS), and
/// at 10 and 20 ms it is closer than the explicit law at 10 ms. A wrong sign or rest position of
/// the spring, or gains not scaled like the explicit law's, would put it tenths of a radian off.
#[test]
fn the_implicit_law_tracks_like_the_explicit_law_and_degrades_less_with_the_step() {
    let Some(m) = model() else { return };
    let fine = sine_tracking(&mut hanging(&m, 0.001, PdIntegration::Explicit));
    let err = |dt, pd| rms_difference(&sine_tracking(&mut hanging(&m, dt, pd)), &fine);
    let explicit_5 = err(0.005, PdIntegration::Explicit);
    let implicit_5 = err(0.005, PdIntegration::Implicit);
    let explicit_10 = err(0.01, PdIntegration::Explicit);
    let implicit_10 = err(0.01, PdIntegration::Implicit);
    let implicit_20 = err(0.02, PdIntegration::Implicit);
    eprintln!(
        "RMS joint error vs explicit 1 ms: explicit 5 ms {explicit_5:.4}, implicit 5 ms {implicit_5:.4}, \
         explicit 10 ms {explicit_10:.4}, implicit 10 ms {implicit_10:.4}, implicit 20 ms {implicit_20:.4} rad"
    );
    assert!(explicit_5 < 3e-3 && implicit_5 < 3e-3, "{explicit_5} {implicit_5}");
    assert!(implicit_10 < explicit_10, "implicit 10 ms {implicit_10} vs explicit 10 ms {explicit_10}");
    assert!(implicit_20 < explicit_10, "implicit 20 ms {implicit_20} vs explicit 10 ms {explicit_10}");
}

/// Holding a pose in the air at a 20 ms step: the implicit law settles where the PD law balances
/// gravity (kp·(q* − q) = τ_gravity, as the explicit law does at 5 ms, test 9a of `sanity.rs`),
/// and the torque it reports is the law evaluated at the end of the substep, within the effort
/// limits.
#[test]
fn the_implicit_law_at_a_coarse_step_holds_against_gravity_and_reports_its_torque() {
    let Some(m) = model() else { return };
    let mut w = hanging(&m, 0.02, PdIntegration::Implicit);
    let zero = [0.0; NUM_JOINTS];
    for _ in 0..150 {
        assert!(w.step(&zero).is_ok());
    }
    let r = w.robot();
    let (kp, kd, effort) = (m.kp(), m.kd(), m.effort_limits());
    let q_default = m.default_pose(DefaultPose::Standing);
    let hold = m.gravity_holding_torques(&r.q, SimConfig::default().gravity);
    for j in 0..NUM_JOINTS {
        let law = kp[j] * (q_default[j] - r.q[j]) - kd[j] * r.qd[j];
        assert!((r.tau[j] - law).abs() < 1e-3 * (1.0 + law.abs()), "joint {j}: τ {} vs law {law}", r.tau[j]);
        assert!(r.tau[j].abs() <= effort[j], "joint {j}: τ {} beyond {}", r.tau[j], effort[j]);
        assert!(
            (r.tau[j] - hold[j]).abs() < 0.3 + 0.05 * hold[j].abs(),
            "joint {j} ({}): PD torque {:.3} N·m vs gravity torque {:.3} N·m",
            m.joints()[j].name,
            r.tau[j],
            hold[j]
        );
    }
}

/// A target step the wrists cannot follow within their 5 N·m: on the saturated substeps the
/// implicit law falls back to the clipped explicit torque, so the reported torque never exceeds
/// the limit by more than the end-of-substep law of an unsaturated joint can (checked: never
/// beyond 5 %), and the joint still reaches its target.
#[test]
fn saturated_joints_take_the_clipped_torque() {
    let Some(m) = model() else { return };
    let mut w = hanging(&m, 0.01, PdIntegration::Implicit);
    let scale = w.config().action_scale;
    let wrists: Vec<usize> = (0..NUM_JOINTS)
        .filter(|&j| m.joints()[j].name.contains("wrist") && m.effort_limits()[j] <= 5.0)
        .collect();
    assert!(!wrists.is_empty(), "the G1 has 5 N·m wrist joints");
    let (lo, hi) = (m.lower_limits(), m.upper_limits());
    let q0 = m.default_pose(DefaultPose::Standing);
    let step: [f32; NUM_JOINTS] = std::array::from_fn(|j| {
        if !wrists.contains(&j) {
            0.0
        } else if q0[j] + 0.5 < hi[j] - 0.01 {
            0.5
        } else {
            (-0.5f32).max(lo[j] + 0.01 - q0[j])
        }
    });
    let action: [f32; NUM_JOINTS] = std::array::from_fn(|j| step[j] / scale);
    let effort = m.effort_limits();
    let mut saturated = 0;
    for _ in 0..100 {
        assert!(w.step(&action).is_ok());
        let r = w.robot();
        for &j in &wrists {
            assert!(
                r.max_abs_tau[j] <= effort[j] * 1.05,
                "joint {j}: |τ| {} vs {}",
                r.max_abs_tau[j],
                effort[j]
            );
            if r.max_abs_tau[j] >= effort[j] - 1e-4 {
                saturated += 1;
            }
        }
    }
    assert!(saturated > 0, "the 0.5 rad step must saturate a wrist");
    let q = w.robot().q;
    for &j in &wrists {
        assert!((q[j] - (q0[j] + step[j])).abs() < 0.05, "joint {j} at {} for {}", q[j], q0[j] + step[j]);
    }
}
