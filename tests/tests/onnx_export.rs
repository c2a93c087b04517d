//! Issue 17 item 5: an exported ONNX policy passes the `onnx` package's full checker and gives
//! our own inference's actions in ONNX Runtime (`tools/onnx/run_policy.py`, the `onnx` and
//! `onnxruntime` Python packages), on observations of the real
//! sit_down env, within 1e-5 — for the shipped policy and for a variant of it with an
//! observation normalizer and a squashed action head, so every node kind the exporter writes
//! runs in a runtime that is not ours. The metadata ONNX Runtime reads back names the robot's
//! joints, gains and default pose as the deploy runtime uses them.
//!
//! Skipped with a notice when python3 cannot import either package, unless
//! `PHYSHSI_REQUIRE_ONNXRUNTIME=1` (which `.ci/run` sets after installing them).

use physhsi_core::config::parse_set;
use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::inference::{ActionHead, InferencePolicy};
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::learn::normalizer::Normalizer;
use physhsi_core::run::deploy::DeployKit;
use physhsi_core::run::export::export_onnx;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_sit_down::SitDown;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Runs `model` on `obs` with ONNX Runtime: its actions and what it reports of the model.
fn onnxruntime_actions(model: &Path, obs: &Matrix, dir: &Path) -> (Matrix, serde_json::Value) {
    let obs_path = dir.join("obs.f32");
    let out_path = dir.join("actions.f32");
    let bytes: Vec<u8> = obs.data.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&obs_path, bytes).unwrap();
    let out = Command::new("python3")
        .arg(repo_root().join("tools/onnx/run_policy.py"))
        .arg(model)
        .arg(&obs_path)
        .args([obs.rows.to_string(), obs.cols.to_string()])
        .arg(&out_path)
        .output()
        .expect("running tools/onnx/run_policy.py");
    assert!(out.status.success(), "ONNX Runtime failed: {}", String::from_utf8_lossy(&out.stderr));
    let data: Vec<f32> = std::fs::read(&out_path)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the runner's JSON");
    let cols = data.len() / obs.rows;
    (Matrix { rows: obs.rows, cols, data }, info)
}

/// The shipped policy's run configuration (`models/sit_down/config.toml`) with `sets` on top.
fn shipped_settings(sets: &[&str]) -> RunSettings {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let file = repo_root().join("models/sit_down/config.toml");
    RunSettings::build(&SitDown, physhsi_core::Profile::Paper, Some(&file), &sets).unwrap()
}

/// Actor observations of `steps` steps of the sit_down env driven by `policy`, all envs stacked.
fn observations(policy: &InferencePolicy, settings: &mut RunSettings, steps: usize) -> Matrix {
    let assets = physhsi_assets::for_test("onnx_export observations").unwrap();
    let mut built = build_task(&SitDown, settings, &assets).unwrap();
    let mut obs = built.env.reset(11).unwrap().actor;
    let mut all = obs.clone();
    for _ in 0..steps {
        let actions = policy.act(&obs).unwrap();
        obs = built.env.step(&actions).unwrap().obs.actor;
        all.data.extend_from_slice(&obs.data);
        all.rows += obs.rows;
    }
    all
}

#[test]
fn onnx_runtime_gives_our_actions_for_exported_policies() {
    let Some(assets) = physhsi_assets::for_test("onnx_runtime_gives_our_actions_for_exported_policies")
    else {
        return;
    };
    let have = |module| {
        physhsi_assets::python_module_for_test(
            "the ONNX Runtime parity test",
            module,
            "PHYSHSI_REQUIRE_ONNXRUNTIME",
        )
    };
    if !(have("onnxruntime") && have("onnx")) {
        return;
    }
    let shipped_path = repo_root().join("models/sit_down/policy.bin");
    let shipped = InferencePolicy::load(&shipped_path).unwrap();
    let mut settings = shipped_settings(&["env.num_envs=16", "env.threads=1"]);
    let obs = observations(&shipped, &mut settings, 15);
    assert_eq!(obs.rows, 16 * 16);

    // The variant: a normalizer from the observations' own statistics (scaled down so that the
    // clip at 2 is reached), and a squashed head on ranges with and without 0.
    let mut variant = shipped.clone();
    let mut normalizer = Normalizer::new(obs.cols, 2.0);
    normalizer.update(&obs);
    normalizer.var.iter_mut().for_each(|v| *v *= 0.25);
    variant.normalizer = Some(normalizer);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let low: Vec<f32> = (0..29).map(|j| if j % 4 == 0 { 0.2 } else { -rng.random_range(0.5..3.0) }).collect();
    let high: Vec<f32> = (0..29).map(|_| rng.random_range(0.5..3.0)).collect();
    variant.head = ActionHead::Squashed { low, high };

    let kit = DeployKit::new(&SitDown, &settings, &assets).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (k, (name, policy)) in
        [("shipped", &shipped), ("normalized + squashed", &variant)].into_iter().enumerate()
    {
        let model = dir.path().join(format!("policy{k}.onnx"));
        export_onnx(&SitDown, "sit_down", &settings, &assets, policy, &model).unwrap();
        let ours = policy.act(&obs).unwrap();
        let (theirs, info) = onnxruntime_actions(&model, &obs, dir.path());
        assert_eq!((theirs.rows, theirs.cols), (ours.rows, ours.cols), "{name}");
        let diff = ours.data.iter().zip(&theirs.data).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        let spread = ours.data.iter().fold(0.0f32, |m, a| m.max(a.abs()));
        eprintln!(
            "{name}: max |ours − ONNX Runtime| = {diff:e} over {} actions (max |a| {spread})",
            ours.data.len()
        );
        assert!(diff <= 1e-5, "{name}: ONNX Runtime differs from our inference by {diff}");
        assert!(spread > 0.1, "{name}: the actions are not trivially zero");

        let meta = &info["metadata"];
        let parse = |key: &str| -> serde_json::Value {
            serde_json::from_str(meta[key].as_str().unwrap_or_else(|| panic!("metadata {key}"))).unwrap()
        };
        let joints = parse("physhsi.joint_names");
        assert_eq!(joints.as_array().unwrap().len(), 29);
        assert_eq!(joints[0], "left_hip_pitch_joint");
        let kp: Vec<f32> = serde_json::from_value(parse("physhsi.kp")).unwrap();
        assert_eq!(kp, kit.mapping().kp.to_vec());
        let pose: Vec<f32> = serde_json::from_value(parse("physhsi.default_pose")).unwrap();
        assert_eq!(pose, kit.mapping().q_default.to_vec());
        assert_eq!(parse("physhsi.action_scale"), serde_json::json!(0.25));
        assert_eq!(parse("physhsi.control_hz"), serde_json::json!(50));
        let layout: Vec<physhsi_core::learn::env::ObsSlice> =
            serde_json::from_value(parse("physhsi.observation_layout")).unwrap();
        assert_eq!(layout, policy.spec.actor_obs.slices);
        assert_eq!(info["input"]["shape"][1], obs.cols.to_string());
        assert_eq!(info["checker"], "onnx 1.23.2", "the full checker ran");
        let run_config: toml::Table = meta["physhsi.run_config"].as_str().unwrap().parse().unwrap();
        assert_eq!(run_config["sim"]["action_scale"].as_float(), Some(0.25));
    }
}

/// Issue 17 item 7: tract (pure Rust) runs ONNX policies through a layout map — our own
/// export as it is, and one laid out as another framework might (joints in reverse order, its
/// own action scale and default pose), both giving our inference's actions.
#[cfg(feature = "onnx-engine")]
#[test]
fn tract_runs_our_export_and_a_remapped_policy_with_our_actions() {
    use physhsi_core::deploy::Actor;
    use physhsi_core::deploy::onnx_engine::OnnxActor;
    let Some(assets) =
        physhsi_assets::for_test("tract_runs_our_export_and_a_remapped_policy_with_our_actions")
    else {
        return;
    };
    let shipped_path = repo_root().join("models/sit_down/policy.bin");
    let shipped = InferencePolicy::load(&shipped_path).unwrap();
    let mut settings = shipped_settings(&["env.num_envs=8", "env.threads=1"]);
    let obs = observations(&shipped, &mut settings, 3);
    let kit = DeployKit::new(&SitDown, &settings, &assets).unwrap();
    let (names, mapping) = (kit.joint_names(), kit.mapping().clone());
    let dir = tempfile::tempdir().unwrap();

    // Our export, fed as it is.
    export_onnx(&SitDown, "sit_down", &settings, &assets, &shipped, &dir.path().join("ours.onnx")).unwrap();
    std::fs::write(dir.path().join("ours.toml"), "model = \"ours.onnx\"\n[observation]\nsame = true\n")
        .unwrap();

    // The remapped one: output k drives joint 28 − k, with target d' + 0.5·y where
    // d' = d + 0.1, so y = (0.25·a − 0.1) / 0.5 = 0.5·a − 0.2 for our action a.
    let mut remapped = shipped.clone();
    let (w_len, b_len, inputs) = {
        let layers = remapped.actor.layer_params();
        let (inputs, outputs, w, b) = *layers.last().unwrap();
        assert_eq!(outputs, 29);
        (w.len(), b.len(), inputs)
    };
    let n = remapped.actor.num_params();
    let (w_start, b_start) = (n - b_len - w_len, n - b_len);
    let old = remapped.actor.params().to_vec();
    let p = remapped.actor.params_mut();
    for k in 0..29 {
        let j = 28 - k;
        for i in 0..inputs {
            p[w_start + k * inputs + i] = 0.5 * old[w_start + j * inputs + i];
        }
        p[b_start + k] = 0.5 * old[b_start + j] - 0.2;
    }
    physhsi_core::learn::onnx::write_onnx(&remapped, &[], &dir.path().join("theirs.onnx")).unwrap();
    let reversed: Vec<String> = names.iter().rev().map(|n| format!("{n:?}")).collect();
    let pose: Vec<String> = mapping.q_default.iter().rev().map(|q| format!("{}", q + 0.1)).collect();
    std::fs::write(
        dir.path().join("theirs.toml"),
        format!(
            "model = \"theirs.onnx\"\ninput = \"obs\"\noutput = \"actions\"\n[observation]\nsame = true\n[action]\njoints = [{}]\nscale = 0.5\ndefault_pose = [{}]\n",
            reversed.join(", "),
            pose.join(", ")
        ),
    )
    .unwrap();

    let schema = shipped.spec.actor_obs.clone();
    let ours = shipped.act(&obs).unwrap();
    for map in ["ours.toml", "theirs.toml"] {
        let mut actor = OnnxActor::from_map_file(
            &dir.path().join(map),
            &schema,
            &names,
            mapping.q_default,
            mapping.action_scale,
        )
        .unwrap();
        let mut worst = 0.0f32;
        for r in 0..obs.rows {
            let a = actor.act(obs.row(r)).unwrap();
            for (x, y) in a.iter().zip(ours.row(r)) {
                worst = worst.max((x - y).abs());
            }
        }
        eprintln!("{map}: max |tract − ours| = {worst:e} over {} rows", obs.rows);
        assert!(worst <= 1e-5, "{map}: tract's actions differ from ours by {worst}");
    }

    // A map whose output names another value than the model's is refused by name.
    std::fs::write(
        dir.path().join("bad.toml"),
        "model = \"ours.onnx\"\noutput = \"mu\"\n[observation]\nsame = true\n",
    )
    .unwrap();
    let e = OnnxActor::from_map_file(&dir.path().join("bad.toml"), &schema, &names, mapping.q_default, 0.25)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the map names output \"mu\", the model's output is \"actions\""), "{e}");
}
