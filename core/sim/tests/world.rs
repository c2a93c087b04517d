//! World behaviour: state write/read, forward kinematics after a write, blow-up containment,
//! scene objects, self-collision at the default poses, domain-randomization sampling.

use physhsi_math::{Quat, Vec3};
use physhsi_sim::*;
use rand::SeedableRng;
use std::sync::Arc;

fn model() -> Option<Arc<G1Model>> {
    let assets = physhsi_assets::for_test(module_path!())?;
    Some(G1Model::load(&assets, &ModelOptions::default()).unwrap())
}

fn written_state(m: &G1Model) -> RobotStateWrite {
    let mut q = m.default_pose(DefaultPose::Standing);
    q[0] -= 0.4;
    q[3] += 0.5;
    q[18] -= 0.3;
    let mut qd = [0.0; NUM_JOINTS];
    qd[3] = 1.5;
    qd[15] = -2.0;
    RobotStateWrite {
        root_pos: Vec3::new(1.0, -2.0, 0.9),
        root_rot: Quat::from_euler_angles(0.1, -0.05, 0.7),
        lin_vel: Vec3::new(0.3, -0.2, 0.1),
        ang_vel: Vec3::new(0.0, 0.2, -0.4),
        q,
        qd,
    }
}

#[test]
fn written_state_reads_back_and_refreshes_link_poses() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    let s = written_state(&m);
    w.write_robot_state(&s).unwrap();
    w.reset_delay_buffer();
    let r = w.robot();
    assert!((r.root_pos - s.root_pos).norm() < 1e-5);
    assert!(r.root_rot.angle_to(&s.root_rot) < 1e-5);
    assert!((r.lin_vel_world - s.lin_vel).norm() < 1e-4, "{:?}", r.lin_vel_world);
    assert!((r.ang_vel_world - s.ang_vel).norm() < 1e-5);
    assert!((r.ang_vel_base - s.root_rot.inverse() * s.ang_vel).norm() < 1e-5);
    assert!((r.projected_gravity - s.root_rot.inverse() * Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-6);
    for i in 0..NUM_JOINTS {
        assert!((r.q[i] - s.q[i]).abs() < 1e-5, "q[{i}]");
        assert!((r.qd[i] - s.qd[i]).abs() < 1e-5, "qd[{i}]");
    }
    // Forward kinematics refreshed: every named link sits where the URDF chain puts it.
    for link in Link::ALL {
        let (p, rot) = w.link_pose(link);
        let (lp, lr) = m.link_pose_in_pelvis(link, &s.q);
        let (ep, er) = (s.root_pos + s.root_rot * lp, s.root_rot * lr);
        assert!((p - ep).norm() < 1e-5, "{link:?}: {p:?} vs {ep:?}");
        assert!(rot.angle_to(&er) < 1e-4, "{link:?}");
    }
    // The next steps are calm (the release's pitfall: a stale pose would explode here).
    for _ in 0..5 {
        assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());
    }
    let r = w.robot();
    assert!(r.qd.iter().all(|v| v.abs() < 20.0), "{:?}", r.qd);
}

#[test]
fn absurd_states_are_reported_not_panicked_and_reset() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    let mut s = written_state(&m);
    s.qd[7] = 1.0e4;
    w.write_robot_state(&s).unwrap();
    assert_eq!(
        w.step(&[0.0; NUM_JOINTS]),
        StepHealth::BlownUp(BlowUp::JointVelocity { joint: 7, value: 1.0e4 })
    );
    assert!(!w.step(&[0.0; NUM_JOINTS]).is_ok(), "a blown-up world stays stopped until reset");
    w.reset_to_default();
    assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());

    let mut s = written_state(&m);
    s.lin_vel = Vec3::new(500.0, 0.0, 0.0);
    w.write_robot_state(&s).unwrap();
    assert!(matches!(w.step(&[0.0; NUM_JOINTS]), StepHealth::BlownUp(BlowUp::RootVelocity { .. })));
    w.reset_to_default();

    let mut s = written_state(&m);
    s.q[2] = f32::NAN;
    let e = w.write_robot_state(&s).unwrap_err().to_string();
    assert!(e.contains("RobotStateWrite.q") && e.contains("component 2"), "{e}");
    let mut a = [0.0; NUM_JOINTS];
    a[5] = f32::INFINITY;
    assert_eq!(w.step(&a), StepHealth::BlownUp(BlowUp::NonFinite));
    w.reset_to_default();

    // Deep penetration: the pelvis written 0.3 m into the ground.
    let mut s = written_state(&m);
    s.root_pos.z = 0.2;
    s.lin_vel = Vec3::zeros();
    s.ang_vel = Vec3::zeros();
    s.qd = [0.0; NUM_JOINTS];
    w.write_robot_state(&s).unwrap();
    let h = w.step(&[0.0; NUM_JOINTS]);
    assert!(!h.is_ok(), "{h:?}");
    w.reset_to_default();
    assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());
    assert!((w.robot().root_pos.z - 0.8).abs() < 0.05);
}

#[test]
fn hidden_objects_do_not_collide() {
    let Some(m) = model() else { return };
    let mut w = World::new(m, &SimConfig::default()).unwrap();
    let plat = w
        .add_static_box("platform", Vec3::new(0.3, 0.3, 0.01), Vec3::new(3.0, 0.0, 0.5), Quat::identity())
        .unwrap();
    let b = w
        .add_dynamic_box("box", Vec3::new(0.1, 0.1, 0.1), 100.0, Vec3::new(3.0, 0.0, 0.7), Quat::identity())
        .unwrap();
    w.set_object_enabled(plat, false).unwrap();
    for _ in 0..25 {
        w.step(&[0.0; NUM_JOINTS]);
    }
    let fell = w.object_state(b).unwrap().pos.z;
    assert!(fell < 0.4, "box fell through the hidden platform to {fell}");
    assert!(!w.object_state(plat).unwrap().enabled);
    w.set_object_enabled(plat, true).unwrap();
    w.set_object_pose(b, Vec3::new(3.0, 0.0, 0.65), Quat::identity(), Vec3::zeros(), Vec3::zeros()).unwrap();
    for _ in 0..25 {
        w.step(&[0.0; NUM_JOINTS]);
    }
    let rest = w.object_state(b).unwrap().pos.z;
    assert!((rest - 0.61).abs() < 0.01, "box rests on the shown platform at {rest}");
    let e = w.object_state(ObjectId(9)).unwrap_err().to_string();
    assert!(e.contains("9") && e.contains("2 objects"), "{e}");
    assert!(w.add_static_box("bad", Vec3::new(0.1, -0.1, 0.1), Vec3::zeros(), Quat::identity()).is_err());
}

/// A dynamic box's mass follows its density and its size; a static object has no density.
#[test]
fn a_box_mass_follows_its_density_and_size() {
    let Some(m) = model() else { return };
    let mut w = World::new(m, &SimConfig::default()).unwrap();
    let b = w
        .add_dynamic_box(
            "box",
            Vec3::new(0.15, 0.15, 0.125),
            40.0,
            Vec3::new(3.0, 0.0, 0.2),
            Quat::identity(),
        )
        .unwrap();
    assert!((w.object_mass(b).unwrap() - 0.9).abs() < 1e-4, "0.3 × 0.3 × 0.25 m at 40 kg/m³");
    w.set_object_density(b, 80.0).unwrap();
    assert!((w.object_mass(b).unwrap() - 1.8).abs() < 1e-4);
    w.set_object_half_extents(b, Vec3::new(0.1, 0.1, 0.1)).unwrap();
    w.set_object_density(b, 80.0).unwrap();
    assert!((w.object_mass(b).unwrap() - 0.64).abs() < 1e-4, "0.2 m cube at 80 kg/m³");
    let plat =
        w.add_static_box("platform", Vec3::new(0.2, 0.2, 0.01), Vec3::zeros(), Quat::identity()).unwrap();
    let e = w.set_object_density(plat, 50.0).unwrap_err().to_string();
    assert!(e.contains("platform") && e.contains("static"), "{e}");
    let e = w.set_object_density(b, f32::NAN).unwrap_err().to_string();
    assert!(e.contains("NaN"), "{e}");
}

#[test]
fn default_poses_have_no_self_contact() {
    let Some(m) = model() else { return };
    for pose in [DefaultPose::Standing, DefaultPose::Seated] {
        let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
        let q = m.default_pose(pose);
        w.set_default_pose(&q);
        w.write_robot_state(&RobotStateWrite {
            root_pos: Vec3::new(0.0, 0.0, 1.5),
            root_rot: Quat::identity(),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            q,
            qd: [0.0; NUM_JOINTS],
        })
        .unwrap();
        w.set_root_fixed(true);
        w.reset_delay_buffer();
        assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());
        assert_eq!(w.self_contacts(), vec![], "{pose:?}");
    }
}

#[test]
fn episode_params_are_seeded_bounded_and_applied() {
    let Some(m) = model() else { return };
    let paper = DomainRandomization::for_profile(Profile::Paper);
    let official = DomainRandomization::for_profile(Profile::Official);
    let draw =
        |dr: &DomainRandomization, seed| dr.sample(&m, &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    assert_eq!(draw(&paper, 3), draw(&paper, 3));
    assert_ne!(draw(&paper, 3), draw(&paper, 4));
    let kp = m.kp();
    let effort = m.effort_limits();
    for seed in 0..20 {
        let p = draw(&paper, seed);
        let o = draw(&official, seed);
        for i in 0..NUM_JOINTS {
            assert!((0.85..=1.15).contains(&p.kp_factor[i]) && (0.9..=1.1).contains(&o.kd_factor[i]));
            // paper: a ±0.05 rad target offset expressed as torque kp·Kp_f·δ·strength
            let delta = p.actuation_offset[i] / (kp[i] * p.kp_factor[i] * p.motor_strength[i]);
            assert!(delta.abs() <= 0.05 + 1e-6, "{delta}");
            // release: a torque bias of at most 5 % of the effort limit
            assert!(o.actuation_offset[i].abs() <= 0.05 * effort[i] + 1e-6);
        }
        assert!(p.action_delay <= 4 && (-2.0..=2.0).contains(&p.payload_kg));
        assert_eq!(o.payload_kg, 0.0, "the release loses its payload");
        assert!((0.1..=1.5).contains(&o.friction) && p.friction == 1.0);
        assert!(p.com_shift.iter().all(|v| v.abs() <= 0.05));
    }
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    w.set_episode_params(&draw(&paper, 1)).unwrap();
    let mut bad = draw(&paper, 1);
    bad.action_delay = 5;
    let e = w.set_episode_params(&bad).unwrap_err().to_string();
    assert!(e.contains("action_delay") && e.contains("5"), "{e}");
}

/// The actuation offset acts as specified: with a +2 N·m bias on the left elbow (pelvis fixed),
/// the elbow's steady torque rises by exactly the bias.
#[test]
fn actuation_offset_shifts_the_applied_torque() {
    let Some(m) = model() else { return };
    let run = |offset: f32| {
        let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
        w.set_root_fixed(true);
        let mut p = EpisodeParams::default();
        p.actuation_offset[18] = offset;
        w.set_episode_params(&p).unwrap();
        for _ in 0..100 {
            w.step(&[0.0; NUM_JOINTS]);
        }
        let r = w.robot();
        (r.q[18], r.tau[18])
    };
    let (q0, t0) = run(0.0);
    let (q1, t1) = run(2.0);
    // τ = kp·(q_d − q) + offset: the elbow moves until gravity balances the same total torque,
    // so the PD part drops by ≈ the offset and q rises by ≈ offset/kp = 0.02 rad.
    assert!(((q1 - q0) - 2.0 / 100.0).abs() < 0.004, "Δq = {}", q1 - q0);
    assert!((t1 - t0).abs() < 0.3, "total torque {t0} vs {t1}");
}

/// The collision-model picture renders (a PNG with content); the `#[ignore]`d twin below writes
/// `docs/collision_model.png`.
#[test]
fn collision_picture_renders() {
    let Some(m) = model() else { return };
    let w = World::new(m, &SimConfig::default()).unwrap();
    let shapes = w.collision_shapes();
    assert_eq!(shapes.iter().filter(|s| s.name.starts_with("robot/")).count(), w.model().colliders().len());
    let dir = std::env::temp_dir().join(format!("physhsi-sim-picture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("collision.png");
    physhsi_sim::picture::draw_collision_model(&shapes, &path, "G1 collision model").unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regenerates `docs/collision_model.png`:
/// `cargo test -p physhsi-sim --test world -- --ignored write_collision_picture`.
#[test]
#[ignore = "writes docs/collision_model.png; run by hand after changing the collision model"]
fn write_collision_picture() {
    let Some(m) = model() else { return };
    let w = World::new(m, &SimConfig::default()).unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/collision_model.png");
    physhsi_sim::picture::draw_collision_model(
        &w.collision_shapes(),
        &path,
        "G1 collision boxes, standing default pose",
    )
    .unwrap();
}

/// The action delay counts physics substeps (spec §1.2): with delay 4 the whole first control
/// step (4 substeps) still uses the reset fill, which holds the pose; with delay 3 the last
/// substep already sees the new action. Left elbow, action 1.0 = +0.25 rad, kp 100 → 25 N·m
/// (its effort limit).
#[test]
fn action_delay_is_counted_in_substeps() {
    let Some(m) = model() else { return };
    let first_step_tau = |delay: usize| {
        let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
        w.set_root_fixed(true);
        w.set_episode_params(&EpisodeParams { action_delay: delay, ..EpisodeParams::default() }).unwrap();
        w.reset_delay_buffer();
        let mut a = [0.0; NUM_JOINTS];
        a[18] = 1.0;
        assert!(w.step(&a).is_ok());
        w.robot().max_abs_tau[18]
    };
    let held = first_step_tau(4);
    let commanded = first_step_tau(3);
    assert!(held < 3.0, "delay 4: elbow torque {held} N·m should only hold the pose");
    assert!((commanded - 25.0).abs() < 0.5, "delay 3: elbow torque {commanded} N·m");
}

/// The standing robot written with its lowest collider `depth` into the ground.
fn sunk_standing(m: &G1Model, depth: f32) -> RobotStateWrite {
    let q = m.default_pose(DefaultPose::Standing);
    RobotStateWrite {
        root_pos: Vec3::new(0.0, 0.0, -m.lowest_point_in_pelvis(&q) - depth),
        root_rot: Quat::identity(),
        lin_vel: Vec3::new(0.1, 0.0, 0.0),
        ang_vel: Vec3::zeros(),
        q,
        qd: [0.0; NUM_JOINTS],
    }
}

#[test]
fn lift_out_of_scene_takes_a_sunk_robot_out_of_the_ground_and_keeps_its_joints() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    let s = sunk_standing(&m, 0.03);
    w.write_robot_state(&s).unwrap();
    let depth = w.resting_penetration();
    assert!((depth - 0.03).abs() < 1e-3, "feet 3 cm in the ground, measured {depth}");
    let lift = w.lift_out_of_scene(0.1).unwrap();
    assert!((lift - 0.03).abs() < 1e-3, "lift {lift}");
    assert!(w.resting_penetration() <= LIFT_TOLERANCE_M);
    let r = w.robot();
    assert!((r.root_pos - (s.root_pos + Vec3::new(0.0, 0.0, lift))).norm() < 1e-5, "{:?}", r.root_pos);
    assert!(r.root_rot.angle_to(&s.root_rot) < 1e-6);
    assert!((r.lin_vel_world - s.lin_vel).norm() < 1e-4, "velocities are kept");
    for j in 0..NUM_JOINTS {
        assert!((r.q[j] - s.q[j]).abs() < 1e-5, "joint {j} moved");
    }
    // Already out: nothing to do.
    assert_eq!(w.lift_out_of_scene(0.1).unwrap(), 0.0);
}

#[test]
fn lift_out_of_scene_ignores_side_contacts_and_refuses_too_large_lifts() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    // A wall pressed 2 cm into the robot's front: its normal is horizontal, a lift cannot help.
    let s = sunk_standing(&m, -0.01);
    w.write_robot_state(&s).unwrap();
    let mut front = f32::MIN;
    for c in w.collision_shapes().iter().filter(|c| c.name.starts_with("robot/")) {
        let ShapeKind::Box { half_extents: h } = c.kind else { continue };
        for k in 0..8 {
            let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
            front = front.max((c.pos + c.rot * Vec3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)).x);
        }
    }
    let half = Vec3::new(0.5, 1.0, 1.0);
    let wall_x = front - 0.02;
    w.add_static_box("wall", half, Vec3::new(wall_x + half.x, 0.0, 1.0), Quat::identity()).unwrap();
    assert_eq!(w.resting_penetration(), 0.0, "the robot stands 1 cm above the ground");
    // Too deep for the allowed lift: refused, the state restored.
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    let s = sunk_standing(&m, 0.05);
    w.write_robot_state(&s).unwrap();
    let err = w.lift_out_of_scene(0.02).unwrap_err().to_string();
    assert!(err.contains("robot placement") && err.contains("0.02"), "{err}");
    assert!((w.robot().root_pos - s.root_pos).norm() < 1e-5);
}

#[test]
fn action_for_targets_inverts_the_pd_target_law() {
    let Some(m) = model() else { return };
    let w = World::new(m.clone(), &SimConfig::default()).unwrap();
    let default = *w.default_pose();
    assert_eq!(w.action_for_targets(&default), [0.0; NUM_JOINTS]);
    let scale = w.config().action_scale;
    let targets: JointArray = std::array::from_fn(|j| default[j] + 0.1 * j as f32);
    let a = w.action_for_targets(&targets);
    for j in 0..NUM_JOINTS {
        assert!((default[j] + scale * a[j] - targets[j]).abs() < 1e-6, "joint {j}");
    }
}

#[test]
fn rough_ground_carries_the_robot_and_a_sunk_start_is_lifted_out_of_it() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    // A map raised 3 cm everywhere: a robot standing at the plane's height is 3 cm into it.
    let map = HeightMap { cell_m: 0.2, per_side: 51, heights: vec![0.03; 51 * 51] };
    w.set_terrain(Some((Arc::new(map), 0.8))).unwrap();
    let s = sunk_standing(&m, 0.0);
    w.write_robot_state(&s).unwrap();
    let depth = w.resting_penetration();
    assert!((depth - 0.03).abs() < 2e-3, "feet 3 cm in the map, measured {depth}");
    let lift = w.lift_out_of_scene(0.1).unwrap();
    assert!((0.028..0.033).contains(&lift), "lift {lift}");
    // The plane moved below the map; the recording shows both.
    let shapes = w.collision_shapes();
    let plane = shapes.iter().find(|s| s.name == "ground").unwrap();
    assert!((plane.pos.z - 0.025).abs() < 1e-6, "{plane:?}");
    let terrain = shapes.iter().find(|s| s.name == "terrain").unwrap();
    assert_eq!(terrain.kind, ShapeKind::Terrain { half_size: 5.0, relief: 0.0 });
    // Held in the default pose for 0.2 s, the feet stand on the map, not on the plane.
    let q = m.default_pose(DefaultPose::Standing);
    for _ in 0..10 {
        assert!(w.step(&[0.0; NUM_JOINTS]).is_ok());
    }
    let lowest = w.robot().root_pos.z + m.lowest_point_in_pelvis(&q);
    assert!((0.02..0.04).contains(&lowest), "the lowest point is at {lowest} m");
    // Taken away: the plane is back at z = 0 and nothing else is ground.
    w.set_terrain(None).unwrap();
    assert!(w.terrain().is_none());
    let shapes = w.collision_shapes();
    assert!(shapes.iter().all(|s| s.name != "terrain"));
    assert_eq!(shapes.iter().find(|s| s.name == "ground").unwrap().pos.z, 0.0);
    // A map with the wrong number of heights is refused by name.
    let bad = HeightMap { cell_m: 0.2, per_side: 3, heights: vec![0.0; 8] };
    let err = w.set_terrain(Some((Arc::new(bad), 0.8))).unwrap_err().to_string();
    assert!(err.contains("HeightMap") && err.contains("8 heights"), "{err}");
}

/// The rehearsal's motors: a G1 command (kp, kd, q*, q̇*, τ_ff) applied under the episode's
/// actuator parameters. Hand-computed on hip pitch (joint 0) from the state before each
/// substep: τ = strength·[kp·Kp_f·(q* − q) + kd·Kd_f·(q̇* − q̇)] + τ_ff + offset, and the
/// command taken `action_delay` substeps late (the episode's first command until then).
#[test]
fn motor_commands_take_the_episodes_gain_factors_offset_and_delay() {
    let Some(m) = model() else { return };
    let mut w = World::new(m.clone(), &SimConfig::default()).unwrap();
    w.reset_to_default();
    w.set_root_fixed(true);
    let mut params = EpisodeParams::default();
    params.kp_factor[0] = 1.2;
    params.kd_factor[0] = 0.8;
    params.motor_strength[0] = 0.9;
    params.actuation_offset[0] = 0.5;
    params.action_delay = 2;
    let torque_bias = params.clone();
    w.set_episode_params(&params).unwrap();
    let q0 = m.default_pose(DefaultPose::Standing);
    let command = |offset: f32| {
        let mut c = MotorCommand::disabled();
        c.q = q0;
        c.q[0] += offset;
        c.kp = [50.0; NUM_JOINTS];
        c.kd = [1.0; NUM_JOINTS];
        c.dq[0] = 0.3;
        c.tau[0] = -0.2;
        c
    };
    let (a, b) = (command(0.1), command(-0.1));
    let expected = |c: &MotorCommand, q: f32, qd: f32| {
        0.9 * (50.0 * 1.2 * (c.q[0] - q) + 1.0 * 0.8 * (c.dq[0] - qd)) + c.tau[0] + 0.5
    };
    let step = |w: &mut World, c: &MotorCommand| {
        let before = w.robot();
        assert!(w.step_motors(c, 1).is_ok());
        (before.q[0], before.qd[0], w.robot().tau_raw[0])
    };
    let (q, qd, tau) = step(&mut w, &a);
    assert!((tau - expected(&a, q, qd)).abs() < 1e-4, "{tau} vs {}", expected(&a, q, qd));
    // Two substeps after the command changes to `b`, the motors still follow `a`.
    for _ in 0..2 {
        let (q, qd, tau) = step(&mut w, &b);
        assert!((tau - expected(&a, q, qd)).abs() < 1e-4, "delayed: {tau} vs {}", expected(&a, q, qd));
    }
    let (q, qd, tau) = step(&mut w, &b);
    assert!((tau - expected(&b, q, qd)).abs() < 1e-4, "{tau} vs {}", expected(&b, q, qd));
    // An offset drawn as a position offset (0.01 rad) moves the target instead: it acts through
    // the commanded gains, and a damped joint (kp = 0) feels none of it.
    let position = EpisodeParams {
        position_offset_rad: Some(std::array::from_fn(|j| if j == 0 { 0.01 } else { 0.0 })),
        ..torque_bias
    };
    w.set_episode_params(&position).unwrap();
    w.reset_delay_buffer();
    let (q, qd, tau) = step(&mut w, &a);
    let shifted = 0.9 * (50.0 * 1.2 * (a.q[0] + 0.01 - q) + 0.8 * (a.dq[0] - qd)) + a.tau[0];
    assert!((tau - shifted).abs() < 1e-4, "{tau} vs {shifted}");
    let damped = MotorCommand { kp: [0.0; NUM_JOINTS], ..a };
    w.reset_delay_buffer();
    let (_, qd, tau) = step(&mut w, &damped);
    assert!((tau - (0.9 * 0.8 * (a.dq[0] - qd) + a.tau[0])).abs() < 1e-4, "damped: {tau}");
    // Nominal parameters apply the command exactly and at once.
    w.set_episode_params(&EpisodeParams::default()).unwrap();
    w.reset_delay_buffer();
    let (q, qd, tau) = step(&mut w, &a);
    assert!((tau - (50.0 * (a.q[0] - q) + (a.dq[0] - qd) + a.tau[0])).abs() < 1e-4, "{tau}");
}
