//! `physhsi data replay <clip.pt> --record out.mcap`: the clip played kinematically at 50 Hz.

use crate::scene_record::log_world;
use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_math::{Quat, Vec3};
use physhsi_motion::import::{ImportOptions, clip_from_pt};
use physhsi_motion::interp::QuatInterp;
use physhsi_motion::objects::object_box;
use physhsi_motion::pt::read_pt;
use physhsi_motion::sample::sample_frame;
use physhsi_record::{Provenance, Recorder, StepClock};
use physhsi_sim::{G1Model, ModelOptions, RobotStateWrite, SimConfig, World};
use std::path::PathBuf;

/// Arguments of `data replay`.
#[derive(Debug, Clone, Args)]
pub struct ReplayArgs {
    /// A released `.pt` motion clip.
    pub clip: PathBuf,
    /// Output MCAP file.
    #[arg(long)]
    pub record: PathBuf,
}

/// Replays the clip into the MCAP file.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let archive = read_pt(&args.clip)?;
    let clip = clip_from_pt(&archive, &ImportOptions::default())?;
    let assets = Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions::default())?;
    let mut world = World::new(model, &SimConfig::default())?;
    // Chairs and beds as the scene box `data check` and the tasks use; carried boxes (and the far
    // target) as a box of the data's size centred on the object point.
    let placement = |kind, pos: Vec3, rot: Quat, size: Option<[f32; 3]>| match object_box(kind, pos, &rot) {
        Some(b) => (b.half_extents, b.centre, b.rot),
        None => {
            let size = size.unwrap_or([0.4, 0.4, 0.02]);
            (Vec3::new(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0), pos, rot)
        }
    };
    let object = match &clip.object {
        Some(track) => {
            let (half, _, _) = placement(track.kind, Vec3::zeros(), Quat::identity(), track.size);
            let name = format!("{:?}", track.kind).to_lowercase();
            Some((world.add_static_box(&name, half, Vec3::zeros(), Quat::identity())?, track))
        }
        None => None,
    };
    let mut rec = Recorder::create(&args.record)?;
    rec.provenance(&Provenance {
        tool: "physhsi".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        command: format!("data replay {}", args.clip.display()),
        seed: None,
        config: String::new(),
        extra: [("clip".to_string(), clip.name.clone())].into_iter().collect(),
    })?;
    let steps = (clip.duration() / 0.02).floor() as u64 + 1;
    let clock = StepClock::POLICY_50HZ;
    for k in 0..steps {
        let frame = k as f32 * 0.02 * clip.fps;
        let f = sample_frame(&clip, frame, QuatInterp::Slerp);
        let mut q = [0.0; 29];
        q.copy_from_slice(&f.joint_pos);
        let zero = Vec3::zeros();
        world.write_robot_state(&RobotStateWrite {
            root_pos: f.root_pos,
            root_rot: f.root_rot,
            lin_vel: zero,
            ang_vel: zero,
            q,
            qd: [0.0; 29],
        })?;
        if let (Some((id, track)), Some((pos, rot))) = (object, f.object) {
            let (_, centre, rot) = placement(track.kind, pos, rot, track.size);
            world.set_object_pose(id, centre, rot, zero, zero)?;
        }
        log_world(&mut rec, clock.at(k), 0, &world)?;
    }
    let done = rec.finish()?;
    say!(
        "replayed {} ({} frames at 50 Hz) into {} ({} messages, {} bytes)",
        clip.name,
        steps,
        done.path.display(),
        done.message_count,
        done.size_bytes
    );
    Ok(())
}
