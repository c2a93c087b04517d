//! sit_down's numbers pinned (issue 14, item 3): the actor and critic observations, the
//! discriminator features and every reward term of a fixed rollout (both profiles, 6 envs, a
//! seeded reset and 8 steps of fixed actions) against `fixtures/sit_down_pinned.json`, which
//! was written by the code before the task kit moved into core. A refactor that changes what
//! sit_down computes fails here.
//!
//! Each observation is compared per named slice (its sum and its sum of squares, per env and
//! step); reward terms and info values are compared one by one. After an intended change,
//! rewrite the fixture with `PHYSHSI_PIN_WRITE=1 cargo test -p physhsi-tests --test
//! integration sit_down_pinned::` and say why in the commit.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::learn::env::{ObsSchema, VecEnv};
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::task::NUM_JOINTS;
use physhsi_task_sit_down::SitDown;
use serde_json::{Map, Value, json};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sit_down_pinned.json");
const ENVS: usize = 6;
const STEPS: usize = 8;

/// Per named slice of `schema`: `[sum, sum of squares]` of each row of `m`.
fn slice_moments(schema: &ObsSchema, m: &Matrix) -> Value {
    let mut out = Map::new();
    let mut at = 0;
    for (k, slice) in schema.slices.iter().enumerate() {
        let len = slice.len;
        let rows: Vec<Value> = (0..m.rows)
            .map(|r| {
                let v = &m.row(r)[at..at + len];
                json!([
                    v.iter().map(|x| *x as f64).sum::<f64>(),
                    v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()
                ])
            })
            .collect();
        out.insert(format!("{k:02}_{}", slice.name), Value::Array(rows));
        at += len;
    }
    Value::Object(out)
}

fn rows(m: &Matrix) -> Value {
    Value::Array((0..m.rows).map(|r| json!(m.row(r))).collect())
}

/// The rollout's pinned values for `profile`.
fn rollout(profile: Profile, assets: &physhsi_assets::Assets) -> Value {
    // Chairs near the robot and seated reference starts, so that every term is exercised.
    let sets = [
        "env.num_envs=6",
        "env.threads=1",
        "task.scene.mode=in_distribution",
        "task.rsi.reference_probability=0.5",
        "task.rsi.sit_weight=0.9",
        "task.rsi.loco_weight=0.1",
    ];
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let mut s = RunSettings::build(&SitDown, profile, None, &sets).unwrap();
    let mut built = build_task(&SitDown, &mut s, assets).unwrap();
    let spec = built.env.spec();
    let obs = built.env.reset(7).unwrap();
    let mut steps = vec![json!({
        "actor": slice_moments(&spec.actor_obs, &obs.actor),
        "critic": slice_moments(&spec.critic_obs, &obs.critic),
    })];
    for k in 0..STEPS {
        let mut actions = Matrix::zeros(ENVS, NUM_JOINTS);
        for e in 0..ENVS {
            for j in 0..NUM_JOINTS {
                actions.row_mut(e)[j] = 0.4 * ((k * 7 + e * 3 + j) as f32 * 0.37).sin();
            }
        }
        let out = built.env.step(&actions).unwrap();
        let amp = out.amp.as_ref().expect("sit_down has AMP features");
        let amp_schema = ObsSchema::new([("window", amp.cols)]);
        steps.push(json!({
            "actor": slice_moments(&spec.actor_obs, &out.obs.actor),
            "critic": slice_moments(&spec.critic_obs, &out.obs.critic),
            "amp": slice_moments(&amp_schema, amp),
            "rewards": rows(&out.rewards),
            "info": rows(&out.info),
            "dones": out.dones,
        }));
    }
    let terms: Vec<&str> = spec.reward_terms.iter().map(|t| t.name.as_str()).collect();
    json!({ "reward_terms": terms, "steps": steps })
}

/// `got` equals `want`: structure exactly, numbers within 1e-4 relative (1e-5 absolute).
fn compare(path: &str, got: &Value, want: &Value, errors: &mut Vec<String>) {
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap_or(f64::NAN), w.as_f64().unwrap_or(f64::NAN));
            // NaN on either side counts as moved.
            let within = (g - w).abs() <= 1e-5 + 1e-4 * w.abs();
            if !within {
                errors.push(format!("{path}: {g} (pinned {w})"));
            }
        }
        (Value::Array(g), Value::Array(w)) if g.len() == w.len() => {
            for (i, (g, w)) in g.iter().zip(w).enumerate() {
                compare(&format!("{path}[{i}]"), g, w, errors);
            }
        }
        (Value::Object(g), Value::Object(w)) if g.len() == w.len() => {
            for (k, w) in w {
                match g.get(k) {
                    Some(g) => compare(&format!("{path}.{k}"), g, w, errors),
                    None => errors.push(format!("{path}.{k}: missing")),
                }
            }
        }
        (g, w) if g == w => {}
        (g, w) => errors.push(format!("{path}: {g} (pinned {w})")),
    }
}

#[test]
fn sit_down_observations_features_and_rewards_are_pinned() {
    let Some(assets) = physhsi_assets::for_test("sit_down_observations_features_and_rewards_are_pinned")
    else {
        return;
    };
    let got = json!({
        "paper": rollout(Profile::Paper, &assets),
        "official": rollout(Profile::Official, &assets),
    });
    if std::env::var_os("PHYSHSI_PIN_WRITE").is_some() {
        std::fs::write(FIXTURE, serde_json::to_string(&got).unwrap() + "\n").unwrap();
        println!("wrote {FIXTURE}");
        return;
    }
    let want: Value = serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    let mut errors = Vec::new();
    compare("", &got, &want, &mut errors);
    assert!(
        errors.is_empty(),
        "{} values moved, first: {:#?}",
        errors.len(),
        &errors[..errors.len().min(20)]
    );
}
