//! Physical sanity checks of issue 2, item 9 (a, c, d); each asserts the numbers it states and
//! prints what it measured (run with `--nocapture` to see them).

use physhsi_math::{Quat, Vec3, euler_xyz};
use physhsi_sim::{Body, DefaultPose, G1Model, ModelOptions, NUM_JOINTS, SimConfig, World};
use std::sync::Arc;

fn model_with(options: ModelOptions) -> Option<Arc<G1Model>> {
    let assets = physhsi_assets::for_test(module_path!())?;
    Some(G1Model::load(&assets, &options).unwrap())
}

fn model() -> Option<Arc<G1Model>> {
    model_with(ModelOptions::default())
}

/// 9a: pelvis fixed 1.5 m up; every joint gets a 0.3 rad step of its PD target (−0.3 where +0.3
/// would leave the joint range; the ankle rolls, whose range is ±0.2618, get +0.2).
///
/// Asserted: |τ| never exceeds the effort limit (and the 5 N·m wrists do saturate); the steady
/// error (mean over the last second of 4 s) times kp equals the static gravity torque computed
/// from the URDF (within 0.3 N·m + 5 %); every joint settles (|q − q(4 s)| < 0.015 rad = 5 % of
/// the step for good) within 3.5 s, and the ankles and shoulder yaws within the 0.3 s.
///
/// Not asserted, because the release's gains make it physically impossible: the issue's "settles
/// within 0.3 s" for every joint. The hip pitch swings the whole 7.2 kg leg (I ≈ 0.55 kg·m²
/// about the hip) with kp 150 and kd 2: ω ≈ √(150/0.55) ≈ 16 rad/s, damping ratio
/// ζ = kd/(2√(kp·I)) ≈ 0.11, so the 5 % settling time is ≈ 3/(ζω) ≈ 2 s; measured: a 0.5 s
/// period decaying by half every ≈ 0.6 s, settled after ≈ 3 s. The settling time of every joint
/// is printed (`--nocapture`).
#[test]
fn joint_steps_settle_with_gravity_sag_and_clipped_torque() {
    // Self-collision off: the test is about the actuator, and inward arm steps touch the torso.
    let Some(m) = model_with(ModelOptions { self_collision: false }) else { return };
    let cfg = SimConfig::default();
    let mut w = World::new(m.clone(), &cfg).unwrap();
    let q0 = m.default_pose(DefaultPose::Standing);
    w.write_robot_state(&physhsi_sim::RobotStateWrite {
        root_pos: Vec3::new(0.0, 0.0, 1.5),
        root_rot: Quat::identity(),
        lin_vel: Vec3::zeros(),
        ang_vel: Vec3::zeros(),
        q: q0,
        qd: [0.0; NUM_JOINTS],
    })
    .unwrap();
    w.set_root_fixed(true);
    w.reset_delay_buffer();
    let (lo, hi) = (m.lower_limits(), m.upper_limits());
    let step: [f32; NUM_JOINTS] = std::array::from_fn(|i| {
        if q0[i] + 0.3 < hi[i] - 0.01 {
            0.3
        } else if q0[i] - 0.3 > lo[i] + 0.01 {
            -0.3
        } else {
            0.2
        }
    });
    let action: [f32; NUM_JOINTS] = std::array::from_fn(|i| step[i] / cfg.action_scale);
    let effort = m.effort_limits();
    let policy_dt = cfg.dt * cfg.decimation as f32;
    let n = (4.0 / policy_dt) as usize; // 4 s
    let mut traj = Vec::with_capacity(n);
    let mut saturated = 0;
    for _ in 0..n {
        assert!(w.step(&action).is_ok());
        let r = w.robot();
        for (i, (&t, &e)) in r.max_abs_tau.iter().zip(&effort).enumerate() {
            assert!(t <= e + 1e-4, "joint {i}: |τ| {t} > {e}");
            if t >= e - 1e-4 {
                saturated += 1;
            }
        }
        traj.push(r.q);
    }
    assert!(saturated > 0, "the 0.3 rad step must saturate the 5 N·m wrists at least once");
    let q_final = *traj.last().unwrap();
    let settle: Vec<f32> = (0..NUM_JOINTS)
        .map(|i| {
            let last_out = traj.iter().rposition(|q| (q[i] - q_final[i]).abs() >= 0.015).map_or(0, |k| k + 1);
            last_out as f32 * policy_dt
        })
        .collect();
    for (i, t) in settle.iter().enumerate() {
        eprintln!("9a: settle time {:<28} {t:.2} s", m.joints()[i].name);
    }
    for (i, &t) in settle.iter().enumerate() {
        assert!(t <= 3.5, "{} takes {t} s to settle", m.joints()[i].name);
    }
    for i in [4, 5, 10, 11, 17, 24] {
        assert!(settle[i] <= 0.3, "{} takes {} s to settle", m.joints()[i].name, settle[i]);
    }
    let target: [f32; NUM_JOINTS] = std::array::from_fn(|i| q0[i] + step[i]);
    let last_second = &traj[traj.len() - (1.0 / policy_dt) as usize..];
    let q_ss: [f32; NUM_JOINTS] =
        std::array::from_fn(|i| last_second.iter().map(|q| q[i]).sum::<f32>() / last_second.len() as f32);
    let hold = m.gravity_holding_torques(&q_ss, cfg.gravity);
    let kp = m.kp();
    let mut worst_err = 0.0f32;
    for i in 0..NUM_JOINTS {
        let sag_torque = kp[i] * (target[i] - q_ss[i]);
        let err = (sag_torque - hold[i]).abs();
        worst_err = worst_err.max(err);
        assert!(
            err < 0.3 + 0.05 * hold[i].abs(),
            "joint {} ({}): kp·error {sag_torque:.3} N·m vs gravity torque {:.3} N·m",
            i,
            m.joints()[i].name,
            hold[i]
        );
    }
    eprintln!("9a: worst |kp·(target − q) − τ_gravity| = {worst_err:.4} N·m");
}

/// 9c (first half): a 0.3 × 0.3 × 0.25 m box (50 kg/m³) resting on a platform drifts < 1 cm in
/// 2 s.
#[test]
fn box_resting_on_a_platform_stays_put() {
    let Some(m) = model() else { return };
    let cfg = SimConfig::default();
    let mut w = World::new(m, &cfg).unwrap();
    let top = 0.5 + 0.01;
    w.add_static_box("platform", Vec3::new(0.2, 0.2, 0.01), Vec3::new(3.0, 0.0, 0.5), Quat::identity())
        .unwrap();
    let start = Vec3::new(3.0, 0.0, top + 0.125);
    let b = w.add_dynamic_box("box", Vec3::new(0.15, 0.15, 0.125), 50.0, start, Quat::identity()).unwrap();
    for _ in 0..100 {
        w.step(&[0.0; NUM_JOINTS]);
    }
    let s = w.object_state(b).unwrap();
    let drift = (s.pos - start).norm();
    eprintln!("9c: box drift after 2 s: {:.5} m, tilt {:.5} rad", drift, s.rot.angle());
    assert!(drift < 0.01, "box drifted {drift} m");
    assert!(s.rot.angle() < 0.01);
}

/// 9c (second half): a box dropped from 3 m follows free fall: after 0.6 s it has fallen
/// ½·g·t² = 1.7658 m and moves at g·t = 5.886 m/s, both within 1 %. (rapier's semi-implicit
/// Euler overshoots the distance by the factor 1 + h/t for an internal step h, i.e. +0.83 % at
/// 0.6 s with one solver iteration per 5 ms substep; the velocity is exact.)
#[test]
fn dropped_box_follows_free_fall() {
    let Some(m) = model() else { return };
    let cfg = SimConfig::default();
    let mut w = World::new(m, &cfg).unwrap();
    let start = Vec3::new(3.0, 0.0, 3.0);
    let b = w.add_dynamic_box("box", Vec3::new(0.15, 0.15, 0.125), 50.0, start, Quat::identity()).unwrap();
    for _ in 0..30 {
        w.step(&[0.0; NUM_JOINTS]);
    }
    let t = 30.0 * cfg.dt * cfg.decimation as f32;
    let s = w.object_state(b).unwrap();
    let fallen = start.z - s.pos.z;
    let expect = 0.5 * cfg.gravity * t * t;
    eprintln!(
        "9c: fell {fallen:.5} m (expected {expect:.5}), speed {:.5} m/s (expected {:.5})",
        -s.lin_vel.z,
        cfg.gravity * t
    );
    assert!((fallen - expect).abs() < 0.01 * expect, "fell {fallen} m, expected {expect}");
    assert!((-s.lin_vel.z - cfg.gravity * t).abs() < 0.01 * cfg.gravity * t);
}

/// 9d: released at the default pose on flat ground with zero actions, the robot stays upright
/// (pelvis above 0.6 m, |roll| and |pitch| below 0.5 rad) for at least 0.5 s, and over
/// 0.2–0.5 s the feet carry the robot's weight within 10 % on average.
#[test]
fn released_robot_stands_and_feet_carry_its_weight() {
    let Some(m) = model() else { return };
    let cfg = SimConfig::default();
    let mut w = World::new(m.clone(), &cfg).unwrap();
    let weight = m.total_mass() * cfg.gravity;
    let policy_dt = cfg.dt * cfg.decimation as f32;
    let mut forces = Vec::new();
    let mut upright_steps = 0;
    for k in 0..50 {
        assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());
        let r = w.robot();
        let (roll, pitch, _) = euler_xyz(&r.root_rot);
        let upright = r.root_pos.z > 0.6 && roll.abs() < 0.5 && pitch.abs() < 0.5;
        if !upright {
            break;
        }
        upright_steps += 1;
        let t = (k + 1) as f32 * policy_dt;
        if (0.2..=0.5).contains(&t) {
            forces.push(w.contact_force(Body::LeftFoot) + w.contact_force(Body::RightFoot));
        }
    }
    let upright_s = upright_steps as f32 * policy_dt;
    let mean = forces.iter().sum::<f32>() / forces.len().max(1) as f32;
    eprintln!(
        "9d: upright for {upright_s:.2} s (of 1 s tested); mean foot force {mean:.1} N vs weight {weight:.1} N ({:+.1} %)",
        100.0 * (mean / weight - 1.0)
    );
    assert!(upright_s >= 0.5, "fell after {upright_s} s");
    assert!((mean - weight).abs() < 0.1 * weight, "foot force {mean} N vs weight {weight} N");
}

/// How long the robot stays upright under the passive PD at the default pose (zero actions),
/// at rest on flat ground, for several solver settings; with the pelvis's xy drift, the mean
/// stance-foot horizontal speed and the time spent upright. A diagnostic for contact
/// fidelity, printed with `-- --ignored --nocapture`.
#[test]
#[ignore]
fn passive_standing_time_over_solver_settings() {
    let Some(m) = model() else { return };
    for (iters, bias) in [(1, false), (1, true), (2, false), (4, false), (4, true)] {
        let cfg = SimConfig { solver_iterations: iters, friction_in_bias_pass: bias, ..SimConfig::default() };
        let mut w = World::new(m.clone(), &cfg).unwrap();
        let policy_dt = cfg.dt * cfg.decimation as f32;
        let start = w.robot().root_pos;
        let mut upright_steps = 0;
        let (mut slip, mut slip_n) = (0.0f32, 0);
        let mut feet_prev = [
            w.link_pose(physhsi_sim::Link::LeftAnklePitch).0,
            w.link_pose(physhsi_sim::Link::RightAnklePitch).0,
        ];
        for _ in 0..250 {
            if !w.step(&[0.0; NUM_JOINTS]).is_ok() {
                break;
            }
            let r = w.robot();
            let (roll, pitch, _) = euler_xyz(&r.root_rot);
            if !(r.root_pos.z > 0.6 && roll.abs() < 0.5 && pitch.abs() < 0.5) {
                break;
            }
            upright_steps += 1;
            let feet = [
                w.link_pose(physhsi_sim::Link::LeftAnklePitch).0,
                w.link_pose(physhsi_sim::Link::RightAnklePitch).0,
            ];
            for (k, body) in [Body::LeftFoot, Body::RightFoot].into_iter().enumerate() {
                if w.contact_force(body) > 50.0 {
                    slip += (feet[k] - feet_prev[k]).xy().norm() / policy_dt;
                    slip_n += 1;
                }
            }
            feet_prev = feet;
        }
        let end = w.robot();
        let drift = (end.root_pos - start).xy().norm();
        let (roll, pitch, _) = euler_xyz(&end.root_rot);
        println!(
            "solver iterations {iters}, friction in bias pass {bias}: upright {:.2} s of 5, pelvis xy drift {drift:.3} m, stance-foot slip {:.3} m/s; at the end pelvis z {:.3} m, roll {roll:+.2}, pitch {pitch:+.2} rad",
            upright_steps as f32 * policy_dt,
            slip / slip_n.max(1) as f32,
            end.root_pos.z
        );
    }
}

/// The upright assist (a training aid) holds the default pose up where the passive PD alone
/// falls: zero actions on flat ground for 3 s, once without it (the robot tips over within
/// 1.5 s) and once with a 300 N·m/rad spring and 5 N·m·s/rad of damping on the pelvis (it is
/// still upright after 3 s, tilt below 0.3 rad, pelvis above 0.6 m). Measured (2026-12-21):
/// passive 0.74 s; with 300 N·m/rad and damping 0, 5 or 10 upright for the whole 3 s (pitch
/// 0.03–0.06 rad at the end), with 150 N·m/rad it tips over at 1.04 s; damping 20 or more is
/// unstable at the 5 ms explicit step (tipped over within 0.42 s, spinning at 45–68 rad/s):
/// the pelvis alone, not the whole robot, takes the torque.
#[test]
fn upright_assist_keeps_the_passive_default_pose_standing() {
    let Some(m) = model() else { return };
    let cfg = SimConfig::default();
    let upright_time = |assist: physhsi_sim::UprightAssist| {
        let mut w = World::new(m.clone(), &cfg).unwrap();
        w.set_upright_assist(assist);
        let policy_dt = cfg.dt * cfg.decimation as f32;
        let mut t = 0.0;
        while t < 3.0 {
            assert!(w.step(&[0.0; NUM_JOINTS]).is_ok(), "blow-up at {t} s");
            let r = w.robot();
            let (roll, pitch, _) = euler_xyz(&r.root_rot);
            if !(r.root_pos.z > 0.6 && roll.abs() < 0.3 && pitch.abs() < 0.3) {
                break;
            }
            t += policy_dt;
        }
        t
    };
    let passive = upright_time(physhsi_sim::UprightAssist::OFF);
    let assisted = upright_time(physhsi_sim::UprightAssist { stiffness: 300.0, damping: 5.0 });
    eprintln!("upright: passive {passive:.2} s, assisted {assisted:.2} s (of 3 s)");
    assert!(passive < 1.5, "the passive default pose stood {passive} s: the comparison says nothing");
    assert!(assisted >= 3.0, "assisted, the robot tipped over after {assisted} s");
}
