//! `physhsi data joints`: the G1's joint table as physhsi loads it (URDF order and limits, the
//! spec's PD gains, both default poses), as JSON for tools outside Rust (the MuJoCo
//! cross-checks in `tools/mujoco/` build their PD law from it instead of a copy of the gains).

use clap::Args;
use physhsi_files::say;
use physhsi_sim::{DefaultPose, G1Model, ModelOptions};
use serde::Serialize;

/// Arguments of `data joints` (none).
#[derive(Debug, Args)]
pub struct JointsArgs {}

/// One joint of the table.
#[derive(Debug, Serialize)]
struct JointRow<'a> {
    name: &'a str,
    kp: f32,
    kd: f32,
    effort: f32,
    lower: f32,
    upper: f32,
    standing_default: f32,
    seated_default: f32,
}

/// Prints the table as one JSON array, joints in `joint_id.txt` order.
pub fn run(_args: &JointsArgs) -> anyhow::Result<()> {
    let model = G1Model::load(&physhsi_assets::Assets::locate()?, &ModelOptions::default())?;
    let (standing, seated) =
        (model.default_pose(DefaultPose::Standing), model.default_pose(DefaultPose::Seated));
    let rows: Vec<JointRow> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| JointRow {
            name: &j.name,
            kp: j.kp,
            kd: j.kd,
            effort: j.effort,
            lower: j.lower,
            upper: j.upper,
            standing_default: standing[i],
            seated_default: seated[i],
        })
        .collect();
    say!("{}", serde_json::to_string(&rows)?);
    Ok(())
}
