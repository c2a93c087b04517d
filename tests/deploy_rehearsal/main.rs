//! Real-time tests of the `physhsi` binary: deploy rehearsals at 50 Hz over DDS. They live in
//! their own test binary, apart from `tests/binary`, because cargo runs test binaries one after
//! another: nothing else of `cargo test` shares the two cores with a rehearsal. Within this
//! binary [`one_at_a_time`] runs them one after another too; side by side, two rehearsals (each
//! a simulator serving states plus a 50-Hz policy loop) starved each other's threads in CI, and
//! the late states tipped the robot over (the report's `late_substeps`, trigger `tilt`).

use std::process::Command;
use std::sync::{Mutex, MutexGuard};

fn physhsi() -> Command {
    Command::new(env!("CARGO_BIN_EXE_physhsi"))
}

/// Held by each test for its whole run (a failed test's poisoned lock is taken over: the
/// next test still runs, alone).
fn one_at_a_time() -> MutexGuard<'static, ()> {
    static REAL_TIME: Mutex<()> = Mutex::new(());
    REAL_TIME.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Settings that keep a rehearsal short: 3-s episodes from the in-distribution scenes, a
/// 0.5-s soft start. These tests check the plumbing while other programs may share the two
/// cores (quiet rehearsals already saw states 20–96 ms apart, BENCHMARKS.md "deploy"), so the
/// stale-state limit and the watchdog are loosened; both triggers have their own tests
/// (`deploy_safety`).
const SHORT_REHEARSAL: &[&str] = &[
    "--scenes",
    "in-distribution",
    "--set",
    "task.episode_length_s=3.0",
    "--set",
    "deploy.soft_start_s=0.5",
    "--set",
    "deploy.safety.max_state_age_ms=500",
    "--set",
    "deploy.safety.watchdog_ms=1000",
];

fn json_file(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Issue 17's "done when": `physhsi run sit_down --mode deploy` completes a rehearsal episode
/// against the simulated robot over DDS (this process serves it on a private loopback), with
/// the perception chain in the loop (rendered frames → AprilTags → the estimator → the
/// localization the runtime reads), and the deploy log opens with a tick per control period.
#[test]
fn deploy_completes_a_rehearsal_episode_over_dds() {
    let _alone = one_at_a_time();
    if physhsi_robot::isolation::rerun_isolated("deploy_completes_a_rehearsal_episode_over_dds") {
        return;
    }
    let Some(_) = physhsi_assets::for_test("deploy_completes_a_rehearsal_episode_over_dds") else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = physhsi()
        .args(["run", "sit_down", "--mode", "deploy", "--robot", "rehearsal", "--episodes", "1", "--out"])
        .arg(dir.path())
        .args(SHORT_REHEARSAL)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report = json_file(&dir.path().join("deploy/deploy.json"));
    let ep = &report["episodes"][0];
    // The simulated operator pressed stop when the simulator graded the episode.
    assert_eq!(ep["runtime"]["trigger"]["trigger"], "operator_stop", "{report}");
    assert_eq!(ep["runtime"]["stopped_in"], "policy", "{report}");
    let ticks = ep["runtime"]["policy_ticks"].as_u64().unwrap();
    let graded = ep["rehearsal"]["duration_s"].as_f64().unwrap();
    assert!(graded > 0.0 && graded <= 3.0 + 0.02, "{report}");
    // The policy ran at 50 Hz for the graded episode, give or take a tick or two of latency.
    assert!((ticks as f64 - 50.0 * graded).abs() <= 3.0, "{ticks} policy ticks for {graded} s: {report}");
    // Perception in the loop (the default `deploy.perception.source = "camera"`): a frame
    // every 0.1 s of the episode reached the estimator, and its error was measured.
    let perception = &ep["rehearsal"]["perception"];
    assert!(perception["frames"].as_u64().unwrap() as f64 >= 10.0 * graded - 2.0, "{report}");
    assert!(perception["mean_error_m"].as_f64().is_some_and(|e| e < 0.5), "{report}");
    assert_eq!(report["simulator"]["perception_failures"], 0, "{report}");
    let served = &report["served"];
    assert_eq!(served["bad_crc"], 0, "{report}");
    assert!(served["commands"].as_u64().unwrap() >= ticks, "{report}");
    let log = physhsi_core::record::RecordingReader::open(dir.path().join("deploy/deploy.mcap")).unwrap();
    let logged = log.channel("/deploy/tick").unwrap().message_count;
    assert_eq!(logged, report["timing"]["ticks"].as_u64().unwrap(), "{report}");
}

/// The same rehearsal from two processes: `physhsi robot sim` serves the simulated robot and
/// `physhsi run --mode deploy --robot dds` drives it, as it would drive a G1.
#[test]
fn deploy_drives_the_simulated_robot_of_another_process() {
    let _alone = one_at_a_time();
    if physhsi_robot::isolation::rerun_isolated("deploy_drives_the_simulated_robot_of_another_process") {
        return;
    }
    let Some(_) = physhsi_assets::for_test("deploy_drives_the_simulated_robot_of_another_process") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let report_path = dir.path().join("robot.json");
    let mut robot = physhsi()
        .args(["robot", "sim", "sit_down", "--episodes", "1", "--report"])
        .arg(&report_path)
        .args(SHORT_REHEARSAL)
        .spawn()
        .unwrap();
    let out = physhsi()
        .args(["run", "sit_down", "--mode", "deploy", "--robot", "dds", "--interface", "lo", "--out"])
        .arg(dir.path())
        .args(SHORT_REHEARSAL)
        .output()
        .unwrap();
    let status = robot.wait().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(status.success(), "physhsi robot sim failed");
    let robot_report = json_file(&report_path);
    let deploy_report = json_file(&dir.path().join("deploy/deploy.json"));
    assert_eq!(robot_report["episodes"].as_array().unwrap().len(), 1, "{robot_report}");
    assert_eq!(robot_report["served"]["bad_crc"], 0);
    assert_eq!(
        deploy_report["episodes"][0]["runtime"]["trigger"]["trigger"], "operator_stop",
        "{deploy_report}"
    );
    assert!(
        deploy_report["episodes"][0]["runtime"]["policy_ticks"].as_u64().unwrap() > 100,
        "{deploy_report}"
    );
}
