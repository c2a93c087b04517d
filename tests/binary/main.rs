//! Tests of the `physhsi` binary: the built-in tasks are registered and usage errors exit with 2
//! (its real-time deploy rehearsals are in `tests/deploy_rehearsal`).

use std::process::Command;

fn physhsi() -> Command {
    Command::new(env!("CARGO_BIN_EXE_physhsi"))
}

#[test]
fn every_built_in_task_is_registered_once() {
    let out = physhsi().arg("list").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    const BUILT_IN: &[&str] = &["lie_down", "sit_down", "stand_up", "stylized_loco"];
    for task in BUILT_IN {
        assert_eq!(text.lines().filter(|l| l.split_whitespace().next() == Some(*task)).count(), 1, "{text}");
    }
}

#[test]
fn usage_errors_exit_with_2() {
    let out = physhsi().args(["run", "sit_down", "--mode", "fly"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = physhsi().args(["run", "sit_dwn", "--mode", "train"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sit_down"));
}

#[test]
fn bad_overrides_name_the_key_and_the_known_ones() {
    let out = physhsi().args(["config", "sit_down", "--set", "learn.ppo.clipp=0.1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("learn.ppo.clipp") && err.contains("clip"), "{err}");
}

#[test]
fn the_effective_config_switches_with_the_profile() {
    let paper = physhsi().args(["config", "sit_down"]).output().unwrap();
    let official = physhsi().args(["config", "sit_down", "--profile", "official"]).output().unwrap();
    assert!(paper.status.success() && official.status.success());
    let (p, o) = (String::from_utf8_lossy(&paper.stdout), String::from_utf8_lossy(&official.stdout));
    assert!(p.contains("profile = \"paper\"") && o.contains("profile = \"official\""));
    assert!(p.contains("history_length = 5") && o.contains("history_length = 6"), "{p}\n{o}");
}

/// The policy shipped in the repository (`models/sit_down/policy.bin`).
fn shipped_policy() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/sit_down/policy.bin")
}

#[test]
fn policy_info_describes_the_shipped_policy() {
    let out = physhsi().args(["policy", "info"]).arg(shipped_policy()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    // The actor reads sit_down's observation and writes the G1's 29 joint targets.
    assert!(text.contains("→ 29 ("), "{text}");
    assert!(text.lines().any(|l| l.trim() == "history[t-0].dof_pos [29]"), "{text}");
}

#[test]
fn policy_export_round_trips_and_bad_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.bin");
    let out =
        physhsi().args(["policy", "export"]).arg(shipped_policy()).arg("--out").arg(&copy).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read(&copy).unwrap(),
        std::fs::read(shipped_policy()).unwrap(),
        "export changed the file"
    );

    let junk = dir.path().join("junk.bin");
    std::fs::write(&junk, b"not a policy").unwrap();
    let out = physhsi().args(["policy", "info"]).arg(&junk).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("junk.bin"), "{err}");
}

/// `physhsi export --onnx` takes the run's config beside the policy, writes the model and
/// names what it wrote; a policy exported for a task it was not trained for is refused with
/// both layouts' sizes. (ONNX Runtime runs the file in `tests/tests/onnx_export.rs`.)
#[test]
fn onnx_export_writes_the_model_and_refuses_the_wrong_task() {
    let Some(assets) = physhsi_assets::for_test("onnx_export_writes_the_model_and_refuses_the_wrong_task")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("sit_down.onnx");
    let export = |task: &str| {
        physhsi()
            .env("PHYSHSI_ASSETS", assets.root())
            .arg("export")
            .arg(shipped_policy())
            .args(["--task", task, "--onnx"])
            .arg(&model)
            .output()
            .unwrap()
    };
    let out = export("sit_down");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("585 → 29 ONNX") && said.contains("physhsi.joint_names"), "{said}");
    // The 203 165 parameters as raw floats, and little else.
    let bytes = std::fs::metadata(&model).unwrap().len();
    assert!((4 * 203_165..4 * 203_165 + 64 * 1024).contains(&bytes), "{bytes} bytes");

    std::fs::remove_file(&model).unwrap();
    // The wrong task: sit_down's config does not fit lie_down, and without it the layouts differ.
    let out = export("lie_down");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("config.toml: unknown config key `task.rsi.sit_weight`"), "{err}");
    let alone = dir.path().join("policy.bin");
    std::fs::copy(shipped_policy(), &alone).unwrap();
    let out = physhsi()
        .env("PHYSHSI_ASSETS", assets.root())
        .arg("export")
        .arg(&alone)
        .args(["--task", "lie_down", "--onnx"])
        .arg(&model)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another actor input (585 values) than task `lie_down`"), "{err}");
    assert!(err.contains("task.chair_pos[3] against"), "{err}");
    assert!(!model.exists(), "nothing is written for a refused export");
}

/// `--starts reference`: every evaluation episode starts from a clip state, and the report
/// says so (the paper's protocol, tested in the smoke test, starts none there).
#[test]
fn evaluation_from_reference_starts_is_reported_as_such() {
    let Some(assets) = physhsi_assets::for_test("evaluation_from_reference_starts_is_reported_as_such")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = physhsi()
        .env("PHYSHSI_ASSETS", assets.root())
        .args(["run", "sit_down", "--mode", "eval", "--starts", "reference", "--scenes", "in-distribution"])
        .args(["--episodes", "3", "--seeds", "1", "--set", "task.episode_length_s=0.5", "--checkpoint"])
        .arg(shipped_policy())
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report = dir.path().join("eval_in_distribution_reference_starts/eval.json");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["starts"], "reference");
    assert_eq!(json["reference_start_episodes"], 3, "{json}");
}

/// A reader that closes stdout early (`physhsi config sit_down | head -1`) ends the command
/// quietly with success, not with a panic about a broken pipe.
#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    let mut child = physhsi()
        .args(["config", "sit_down"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("panicked"), "{:?}: {err}", out.status);
}

/// `physhsi data joints` prints the joint table tools outside Rust build their PD law from: the
/// 29 joints in order with the spec's gains, the URDF's limits and both default poses.
#[test]
fn the_joint_table_is_printed_in_joint_order_with_the_spec_gains() {
    let Some(assets) = physhsi_assets::for_test("the_joint_table_is_printed_in_joint_order") else { return };
    let out = physhsi().env("PHYSHSI_ASSETS", assets.root()).args(["data", "joints"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let joints: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(joints.len(), 29);
    assert_eq!(joints[0]["name"], "left_hip_pitch_joint");
    let knee = &joints[3];
    assert_eq!(
        (knee["name"].as_str(), knee["kp"].as_f64(), knee["kd"].as_f64()),
        (Some("left_knee_joint"), Some(300.0), Some(4.0))
    );
    assert!((knee["standing_default"].as_f64().unwrap() - 0.3).abs() < 1e-6);
    assert!((knee["seated_default"].as_f64().unwrap() - 1.2).abs() < 1e-6);
    assert!(joints.iter().all(|j| j["effort"].as_f64().is_some_and(|e| e > 0.0)));
}

#[test]
fn styles_are_listed_and_picked_by_name() {
    let out = physhsi().arg("list").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for style in ["--style dinosaur", "--style highknee"] {
        assert!(text.contains(style), "{text}");
    }
    let out = physhsi().args(["config", "stylized_loco", "--style", "highknee"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("style = \"highknee\""));
    // --set still wins over the style's overrides.
    let out = physhsi()
        .args(["config", "stylized_loco", "--style", "highknee", "--set", "task.style=dinosaur"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("style = \"dinosaur\""));
    let out = physhsi().args(["config", "stylized_loco", "--style", "moonwalk"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("moonwalk") && err.contains("dinosaur, highknee"), "{err}");
    let out = physhsi().args(["config", "sit_down", "--style", "dinosaur"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("offers no styles"));
}

#[test]
fn data_mirror_and_retime_write_clips_and_bad_speeds_are_named() {
    let Some(assets) =
        physhsi_assets::for_test("data_mirror_and_retime_write_clips_and_bad_speeds_are_named")
    else {
        return;
    };
    let clip = assets.dataset_dir().join("dataset_styleloco/Dinosaur_FW.pt");
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| physhsi().env("PHYSHSI_ASSETS", assets.root()).args(args).output().unwrap();
    let (mirrored, quick) = (dir.path().join("m.clip.npz"), dir.path().join("q.clip.npz"));
    let out = run(&["data", "mirror", clip.to_str().unwrap(), "--out", mirrored.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out =
        run(&["data", "retime", clip.to_str().unwrap(), "--speed", "1.25", "--out", quick.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let load =
        |p: &std::path::Path| physhsi_core::motion::library::load_clip_file(p, None, Some(60.0)).unwrap();
    let (source, m, q) = (load(&clip), load(&mirrored), load(&quick));
    assert_eq!(m.frames(), source.frames());
    assert_eq!(q.frames(), ((source.frames() - 1) as f32 / 1.25).floor() as usize + 1);
    assert!(m.provenance.adjustments.iter().any(|a| a.starts_with("mirrored")));
    let out =
        run(&["data", "retime", clip.to_str().unwrap(), "--speed", "9", "--out", quick.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("Dinosaur_FW.pt") && err.contains("speed 9"), "{err}");
}
