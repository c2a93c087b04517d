//! Issue 5 item 8, the CI smoke run of sit_down: a small training run (16 envs × 20 iterations)
//! through the public API, then: every logged reward term is finite, the style reward is defined,
//! the trained policy, its reloaded checkpoint and its exported inference policy give identical
//! actions (issue 7, F9), and the evaluation runs and writes its report.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::env::audit::{SCHEMA_NAME, StepAudit};
use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::inference::InferencePolicy;
use physhsi_core::learn::resume::Checkpoint;
use physhsi_core::record::{RecordingReader, topics};
use physhsi_core::run::eval::{EvalPlan, evaluate};
use physhsi_core::run::train::{POLICY_FILE, RecordPlan, TrainPlan, latest_checkpoint, train};
use physhsi_core::run::{RunSettings, Trainer, build_task};
use physhsi_core::task::{SceneSet, Task};
use physhsi_task_sit_down::SitDown;

fn small(extra: &[String]) -> RunSettings {
    let mut sets: Vec<String> = [
        "env.num_envs=16",
        "learn.steps_per_env=12",
        "learn.ppo.minibatches=2",
        "learn.ppo.epochs=2",
        "learn.networks.actor_hidden=[64, 64]",
        "learn.networks.critic_hidden=[64, 64]",
        "learn.amp.hidden=[64, 64]",
        "learn.save_every=10",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.extend_from_slice(extra);
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap()
}

#[test]
fn sit_down_trains_reloads_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("sit_down_trains_reloads_and_evaluates") else { return };
    let dir = tempfile::tempdir().unwrap();
    let plan = TrainPlan {
        out_dir: dir.path().to_path_buf(),
        iterations: Some(20),
        resume: None,
        warm_start: None,
        time_limit: None,
        record: None,
    };
    train(&SitDown, small(&[]), &assets, &plan).unwrap();

    // Every logged number is finite and the style reward is defined.
    let log = std::fs::read_to_string(dir.path().join("train.jsonl")).unwrap();
    let rows: Vec<serde_json::Value> = log.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 20);
    for row in &rows {
        let terms = row["reward_terms"].as_object().expect("reward_terms");
        for name in ["loco", "sit", "dof_vel", "torques", "action_rate", "dof_pos_limits", "torque_limits"] {
            let v = terms[name].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "reward term {name} = {v} in {row}");
        }
        let style = row["reward_style"].as_f64().unwrap_or(f64::NAN);
        assert!(style.is_finite() && style >= 0.0, "style reward {style}");
    }

    // The policy in memory after training, its checkpoint reloaded from disk and the
    // inference-only export give bit-identical actions on the same observations.
    let mut settings = small(&[]);
    let built = build_task(&SitDown, &mut settings, &assets).unwrap();
    let mem_dir = tempfile::tempdir().unwrap();
    let mut trainer =
        Trainer::new(settings.learn.clone(), built.env, built.expert, Some(mem_dir.path().to_path_buf()))
            .unwrap();
    trainer.train_until(3, None).unwrap();
    let in_memory = trainer.inference_policy();
    let reloaded = Checkpoint::load(&mem_dir.path().join("model_3.ckpt")).unwrap().inference_policy();
    let export_path = mem_dir.path().join("exported.bin");
    in_memory.save(&export_path).unwrap();
    let exported = InferencePolicy::load(&export_path).unwrap();
    let obs = trainer.env_mut().reset(9).unwrap();
    let act = in_memory.act(&obs.actor).unwrap();
    assert!(act.data.iter().all(|v| v.is_finite()));
    assert_eq!(reloaded.act(&obs.actor).unwrap().data, act.data, "checkpoint round trip changed the policy");
    assert_eq!(exported.act(&obs.actor).unwrap().data, act.data, "policy export changed the policy");
    // The untrained policy acts differently: the comparison above can fail.
    let mut settings = small(&["learn.seed=99".to_string()]);
    let fresh = build_task(&SitDown, &mut settings, &assets).unwrap();
    let other =
        Trainer::new(settings.learn.clone(), fresh.env, fresh.expert, None).unwrap().inference_policy();
    assert_ne!(other.act(&obs.actor).unwrap().data, act.data);
    // The training run wrote its inference policy too.
    let ck_path = latest_checkpoint(dir.path()).expect("a checkpoint");
    let final_policy = InferencePolicy::load(&dir.path().join(POLICY_FILE)).unwrap();
    let from_ck = InferencePolicy::load(&ck_path).unwrap();
    assert_eq!(final_policy.act(&obs.actor).unwrap().data, from_ck.act(&obs.actor).unwrap().data);

    // The evaluation protocol runs and writes its reports.
    let overrides = SitDown.evaluation_overrides(SceneSet::Full);
    let eval_plan = EvalPlan {
        checkpoint: ck_path,
        episodes: 4,
        seeds: 2,
        scenes: "full".into(),
        starts: "default".into(),
        out_dir: dir.path().join("eval"),
        record: Some(RecordPlan { path: dir.path().join("eval/episodes.mcap"), envs: 2, steps: 60 }),
    };
    let eval_sets = [overrides, vec!["task.episode_length_s=1.0".into()]].concat();
    let settings = small(&eval_sets);
    let report = evaluate(&SitDown, "sit_down", settings, &assets, &eval_plan).unwrap();
    assert_eq!(report.success_rate_per_seed.len(), 2);
    let mean = report.success_rate_per_seed.iter().sum::<f32>() / 2.0;
    assert!(
        (report.success_rate_mean - mean).abs() < 1e-6,
        "mean {} of {:?}",
        report.success_rate_mean,
        report.success_rate_per_seed
    );
    assert_eq!(report.end_reasons.values().sum::<usize>(), 8);
    assert_eq!(report.reference_start_episodes, 0, "the paper's protocol starts from the default pose");
    assert!(report.naturalness.disc_feature_nn_distance.is_some_and(f32::is_finite));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("eval/eval.json")).unwrap()).unwrap();
    for key in
        ["success_rate_mean", "success_rate_std", "episodes", "seeds", "scenes", "mean_episode_length_s"]
    {
        assert!(json.get(key).is_some(), "eval.json lacks {key}");
    }
    assert!(dir.path().join("eval/eval.md").is_file());
    let png = std::fs::metadata(dir.path().join("eval/trajectories.png"));
    assert!(png.as_ref().is_ok_and(|m| m.len() > 1000), "{png:?}");

    // The eval recording holds a step audit per recorded env and step, and every logged term
    // is recomputed bit-exactly from the logged snapshot alone.
    let reader = RecordingReader::open(dir.path().join("eval/episodes.mcap")).unwrap();
    let audits: Vec<StepAudit> = reader
        .json_messages::<StepAudit>(topics::AUDIT, Some(SCHEMA_NAME))
        .unwrap()
        .map(|m| m.unwrap().message)
        .collect();
    // Two envs, one message each per step until the recording (60 steps) or the eval ends;
    // every env ends an episode within its first 50 steps (1 s episodes).
    let per_env = audits.iter().filter(|a| a.env == 0).count();
    assert!((10..=60).contains(&per_env) && audits.len() == 2 * per_env, "{per_env} / {}", audits.len());
    assert!(audits.iter().any(|a| a.end_reason.is_some()), "1 s episodes end within 50 steps");
    let mut settings = small(&eval_sets);
    let built = build_task(&SitDown, &mut settings, &assets).unwrap();
    for a in &audits {
        let names: Vec<&str> = a.terms.iter().map(|t| t.name.as_str()).collect();
        assert!(names.contains(&"sit") && names.contains(&"torque_limits"), "{names:?}");
        let logged: Vec<f32> = a.terms.iter().map(|t| t.value).collect();
        assert_eq!(built.env.reward_values(&a.snapshot), logged, "env {} step {}", a.env, a.recording_step);
        assert!(a.snapshot.object("chair").is_some());
    }
}
