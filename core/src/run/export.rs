//! `physhsi export`: a trained policy as an ONNX file that carries what a runtime needs to
//! drive the G1 with it — the joint order, PD gains, default pose and action scale of the task
//! it was trained on, and the observation layout — beside the graph ([`physhsi_learn::onnx`]).

use super::RunSettings;
use super::deploy::DeployKit;
use crate::task::Task;
use physhsi_assets::Assets;
use physhsi_learn::inference::InferencePolicy;
use std::path::Path;

/// The robot-side metadata of an export: `physhsi.task`, `physhsi.joint_names`, `physhsi.kp`,
/// `physhsi.kd`, `physhsi.default_pose` (JSON arrays in our joint order), `physhsi.action_scale`
/// and `physhsi.control_hz`, and `physhsi.run_config` (the run's effective TOML, `settings`).
/// PD targets are `default_pose + action_scale · action`.
pub fn robot_metadata(task_name: &str, kit: &DeployKit, settings: &RunSettings) -> Vec<(String, String)> {
    let m = kit.mapping();
    let json = |v: &[f32]| serde_json::to_string(v).unwrap_or_default();
    vec![
        ("physhsi.task".into(), task_name.into()),
        ("physhsi.joint_names".into(), serde_json::to_string(&kit.joint_names()).unwrap_or_default()),
        ("physhsi.kp".into(), json(&m.kp)),
        ("physhsi.kd".into(), json(&m.kd)),
        ("physhsi.default_pose".into(), json(&m.q_default)),
        ("physhsi.action_scale".into(), m.action_scale.to_string()),
        ("physhsi.control_hz".into(), kit.control_hz().to_string()),
        ("physhsi.run_config".into(), settings.to_toml()),
    ]
}

/// Writes `policy` for `task` as ONNX to `out`, with the settings it was trained with
/// (`settings`: the run's `config.toml`); checks first that those settings build the actor
/// input the policy expects. Returns the metadata written.
pub fn export_onnx(
    task: &dyn Task,
    task_name: &str,
    settings: &RunSettings,
    assets: &Assets,
    policy: &InferencePolicy,
    out: &Path,
) -> anyhow::Result<Vec<(String, String)>> {
    let mut kit = DeployKit::new(task, settings, assets)?;
    let schema = kit.input()?.schema();
    if schema != policy.spec.actor_obs {
        let first = policy.spec.actor_obs.slices.iter().zip(&schema.slices).find(|(a, b)| a != b);
        let differs = match first {
            Some((a, b)) => {
                format!("first difference: the policy's {}[{}] against {}[{}]", a.name, a.len, b.name, b.len)
            }
            None => "one is a prefix of the other".to_string(),
        };
        anyhow::bail!(
            "the policy was trained on another actor input ({} values) than task `{task_name}` builds with these settings ({} values; {differs}): pass the task and the config it was trained with (--config <run>/config.toml)",
            policy.spec.actor_obs.dim(),
            schema.dim()
        );
    }
    let extra = robot_metadata(task_name, &kit, settings);
    physhsi_learn::onnx::write_onnx(policy, &extra, out)?;
    let mut all = physhsi_learn::onnx::policy_metadata(policy);
    all.extend(extra);
    Ok(all)
}
