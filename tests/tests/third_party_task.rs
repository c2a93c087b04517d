//! A task crate outside `core` registers through `inventory` and runs end to end through the
//! library CLI entry point, with no edit to `core`.

use std::process::Command;

fn fixture() -> Command {
    Command::new(env!("CARGO_BIN_EXE_physhsi-fixture"))
}

#[test]
fn the_fixture_task_is_listed() {
    let out = fixture().arg("list").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("fixture_stand"), "{text}");
    assert!(!text.contains("sit_down"), "the fixture binary links only its own task: {text}");
}

#[test]
fn an_unknown_task_exits_with_2_and_lists_the_known_ones() {
    let out = fixture().args(["run", "no_such_task", "--mode", "train"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown task `no_such_task`") && err.contains("fixture_stand"), "{err}");
}

/// Issue 2 item 8: any run takes `--record out.mcap`; the file holds 50 Hz frame transforms of the
/// named links and the collision boxes of the robot as scene primitives.
#[test]
fn a_run_records_frames_and_collision_primitives_to_mcap() {
    use physhsi_core::record::RecordingReader;
    use physhsi_core::record::messages::{FrameTransforms, SceneUpdate};
    let Some(assets) = physhsi_assets::for_test("a_run_records_frames_and_collision_primitives_to_mcap")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("run.mcap");
    let out = fixture()
        .env("PHYSHSI_ASSETS", assets.root())
        .args(["run", "fixture_stand", "--mode", "train", "--envs", "2", "--iterations", "1"])
        .args(["--set", "learn.steps_per_env=10", "--set", "learn.ppo.minibatches=1"])
        .args(["--set", "learn.networks.actor_hidden=[16]", "--set", "learn.networks.critic_hidden=[16]"])
        .args(["--record-envs", "2", "--record-steps", "6", "--record"])
        .arg(&mcap)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let reader = RecordingReader::open(&mcap).unwrap();
    let tf: Vec<_> = reader.messages::<FrameTransforms>("/tf").unwrap().map(Result::unwrap).collect();
    assert_eq!(tf.len(), 12, "6 steps × 2 envs");
    assert_eq!(tf[2].log_time.nanos() - tf[0].log_time.nanos(), 20_000_000, "50 Hz");
    let frames: Vec<&str> = tf[0].message.transforms.iter().map(|t| t.child_frame_id.as_str()).collect();
    assert!(frames.contains(&"env0/pelvis") && frames.contains(&"env0/left_palm_link"), "{frames:?}");
    let pelvis = tf[0].message.transforms.iter().find(|t| t.child_frame_id == "env0/pelvis").unwrap();
    let z = pelvis.translation.as_ref().unwrap().z;
    assert!((0.5..1.0).contains(&z), "pelvis height {z}");
    let scene: Vec<_> = reader.messages::<SceneUpdate>("/scene/env1").unwrap().map(Result::unwrap).collect();
    assert_eq!(scene.len(), 6);
    let boxes: usize = scene[0].message.entities.iter().map(|e| e.cubes.len()).sum();
    let model = physhsi_sim::G1Model::load(&assets, &Default::default()).unwrap();
    assert_eq!(boxes, model.colliders().len() + 1, "every robot collision box and the ground are drawn");
}

#[test]
fn the_fixture_task_trains_and_writes_a_checkpoint() {
    let Some(assets) = physhsi_assets::for_test("the_fixture_task_trains_and_writes_a_checkpoint") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = fixture()
        .env("PHYSHSI_ASSETS", assets.root())
        .args(["run", "fixture_stand", "--mode", "train", "--envs", "2", "--iterations", "2", "--seed", "3"])
        .args(["--set", "learn.steps_per_env=8", "--set", "learn.ppo.minibatches=2"])
        .args([
            "--set",
            "learn.networks.actor_hidden=[32, 32]",
            "--set",
            "learn.networks.critic_hidden=[32, 32]",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.path().join("train.csv")).unwrap();
    assert_eq!(log.lines().count(), 3, "a header and one row per iteration:\n{log}");
    assert!(log.lines().next().unwrap().contains("pelvis_height"), "every reward term is logged: {log}");
    let config = std::fs::read_to_string(dir.path().join("config.toml")).unwrap();
    assert!(config.contains("target_height"), "the effective config is written: {config}");
    assert!(
        std::fs::read_dir(dir.path()).unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".ckpt"))
    );
}

/// A task without reference motions refuses, by key, what only motions can give: the tracking
/// early termination and the behaviour-cloning labels.
#[test]
fn settings_that_need_reference_motions_are_refused_for_a_task_without_them() {
    use physhsi_core::config::parse_set;
    use physhsi_core::run::{RunSettings, build_task};
    use physhsi_fixture_task::FixtureStand;
    let Some(assets) = physhsi_assets::for_test("settings_that_need_reference_motions_are_refused") else {
        return;
    };
    let build = |set: &str| {
        let sets = [parse_set("env.num_envs=1").unwrap(), parse_set(set).unwrap()];
        let mut settings =
            RunSettings::build(&FixtureStand, physhsi_core::Profile::Paper, None, &sets).unwrap();
        build_task(&FixtureStand, &mut settings, &assets).map(|_| ()).map_err(|e| format!("{e:#}"))
    };
    let err = build("env.reference_max_pelvis_error=0.5").unwrap_err();
    assert!(
        err.contains("env.reference_max_pelvis_error = 0.5") && err.contains("no reference motions"),
        "{err}"
    );
    let err = build("learn.reference_actions.weight=1.0").unwrap_err();
    assert!(err.contains("learn.reference_actions.weight") && err.contains("no reference motions"), "{err}");
    build("env.reference_max_pelvis_error=0.0").unwrap();
}
