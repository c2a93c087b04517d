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
