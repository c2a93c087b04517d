//! `physhsi export <policy> --task <task> --onnx <file>`: a trained policy for other runtimes.

use crate::run::ConfigLayers;
use crate::run::export::export_onnx;
use crate::task::find_task;
use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_learn::inference::InferencePolicy;
use std::path::PathBuf;

/// Arguments of `physhsi export`.
#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// Policy file or either learner's training checkpoint.
    pub policy: PathBuf,
    /// The task the policy was trained for (see `physhsi list`): it gives the joint order,
    /// gains, default pose and observation layout written as metadata.
    #[arg(long)]
    pub task: String,
    /// Output ONNX file (the observation normalizer and the action head folded in).
    #[arg(long)]
    pub onnx: PathBuf,
    /// The configuration the policy was trained with (default: the `config.toml` beside the
    /// policy file, as training runs and `models/<task>/` have it).
    #[command(flatten)]
    pub layers: ConfigLayers,
}

/// Runs `physhsi export`.
pub fn run(mut args: ExportArgs) -> anyhow::Result<()> {
    let task = (find_task(&args.task)?.make)();
    let policy = InferencePolicy::load(&args.policy)?;
    if args.layers.config.is_none() {
        let beside = args.policy.with_file_name("config.toml");
        if beside.is_file() {
            tracing::info!(config = %beside.display(), "the policy's run configuration");
            args.layers.config = Some(beside);
        }
    }
    let settings = args.layers.settings(&*task, &[])?;
    let assets = Assets::locate()?;
    let metadata = export_onnx(&*task, &args.task, &settings, &assets, &policy, &args.onnx)?;
    let size = std::fs::metadata(&args.onnx).map(|m| m.len()).unwrap_or(0);
    say!(
        "{}: {} → {} ONNX ({} KiB), opset {}, metadata: {}",
        args.onnx.display(),
        policy.spec.actor_obs.dim(),
        policy.spec.action_dim,
        size / 1024,
        physhsi_learn::onnx::OPSET,
        metadata.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}
