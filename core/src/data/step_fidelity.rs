//! `physhsi data step-fidelity <skill-yaml>`: does a coarser physics step reproduce the
//! release's 5 ms explicit PD law?
//!
//! For every clip and `--phases` start times, three worlds start from the same re-grounded
//! reference state (the clip's joint velocities, the synthesized chair or bed): the reference
//! (`dt` 0.005 s × 4 substeps per 50 Hz control step), the candidate (`--dt` × `--decimation`,
//! the same control rate) and a *chaos floor* (the reference again with every joint of the
//! initial state moved by 1 mrad). All three track the clip open-loop: at each control step the
//! PD targets are the clip's joints at that time. After 0.5 s and 2 s the candidate's and the
//! floor's differences from the reference are measured: pelvis position (m) and joint RMS (rad).
//!
//! Passing rule: at both horizons, the candidate's median errors are at most twice the floor's
//! plus 1 cm / 10 mrad, and it falls or blows up no more often than the reference. The floor
//! is the divergence a physically irrelevant perturbation already causes in these contact-rich
//! (often falling) open-loop motions: a coarser step that stays within twice that changes no
//! more than the chaos of the motion itself does; the small absolute slack covers motions that
//! stay put, where the floor is near zero.

use super::check::world_at;
use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_motion::library::{LibraryOptions, MotionLib, MotionState};
use physhsi_motion::skills::SkillConfig;
use physhsi_sim::{G1Model, ModelOptions, SimConfig, World};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `data step-fidelity`.
#[derive(Debug, Clone, Args)]
pub struct StepFidelityArgs {
    /// A released skill config (`data/physhsi/config/<task>.yaml`).
    pub skill_config: PathBuf,
    /// Candidate physics step (s).
    #[arg(long, default_value_t = 0.01)]
    pub dt: f32,
    /// Candidate substeps per control step (dt × decimation must be 0.02 s).
    #[arg(long, default_value_t = 2)]
    pub decimation: usize,
    /// Start phases per clip.
    #[arg(long, default_value_t = 6)]
    pub phases: usize,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Differences from the reference at one horizon.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Divergence {
    /// Pelvis position distance (m).
    pub pelvis_m: f32,
    /// Joint-angle RMS difference (rad).
    pub joints_rad: f32,
}

/// Per-skill medians.
#[derive(Debug, Clone, Serialize)]
pub struct SkillFidelity {
    /// Skill.
    pub skill: String,
    /// Rollouts.
    pub rollouts: usize,
    /// Candidate vs reference after 0.5 s (medians).
    pub candidate_0_5s: Divergence,
    /// Candidate vs reference after 2 s.
    pub candidate_2s: Divergence,
    /// Chaos floor (1 mrad perturbation) after 0.5 s.
    pub floor_0_5s: Divergence,
    /// Chaos floor after 2 s.
    pub floor_2s: Divergence,
    /// Rollouts the reference fell in (pelvis < 0.3 m without an object) or blew up.
    pub reference_failed: usize,
    /// Rollouts the candidate fell in or blew up.
    pub candidate_failed: usize,
    /// The passing rule of the module documentation.
    pub passes: bool,
}

struct Rollout {
    /// (0.5 s, 2 s) divergences of the candidate and of the floor.
    candidate: [Divergence; 2],
    floor: [Divergence; 2],
    reference_failed: bool,
    candidate_failed: bool,
}

fn divergence(a: &World, b: &World) -> Divergence {
    let (ra, rb) = (a.robot(), b.robot());
    let sq: f32 = ra.q.iter().zip(&rb.q).map(|(x, y)| (x - y).powi(2)).sum();
    Divergence { pelvis_m: (ra.root_pos - rb.root_pos).norm(), joints_rad: (sq / ra.q.len() as f32).sqrt() }
}

/// Tracks the clip open-loop in the three worlds for 2 s from `t0`.
fn rollout(
    model: &Arc<G1Model>,
    lib: &MotionLib,
    clip: usize,
    t0: f32,
    candidate_cfg: &SimConfig,
) -> anyhow::Result<Rollout> {
    let reference_cfg = SimConfig::default();
    let start = lib.state(clip, t0, true);
    let (mut reference, object) = world_at(model, &reference_cfg, &start, true)?;
    let (mut candidate, _) = world_at(model, candidate_cfg, &start, true)?;
    let mut nudged: MotionState = start.clone();
    nudged.joint_pos.iter_mut().for_each(|q| *q += 1e-3);
    let (mut floor, _) = world_at(model, &reference_cfg, &nudged, true)?;
    let control_dt = reference_cfg.dt * reference_cfg.decimation as f32;
    let duration = lib.duration(clip);
    let mut out = Rollout {
        candidate: [Divergence::default(); 2],
        floor: [Divergence::default(); 2],
        reference_failed: false,
        candidate_failed: false,
    };
    let fell = |w: &World| object.is_none() && w.robot().root_pos.z < 0.3;
    for k in 1..=100usize {
        let t = (t0 + k as f32 * control_dt).min(duration);
        let target = lib.state(clip, t, true);
        let mut q = [0.0; 29];
        q.copy_from_slice(&target.joint_pos);
        let action = reference.action_for_targets(&q);
        out.reference_failed |= !reference.step(&action).is_ok() || fell(&reference);
        out.candidate_failed |= !candidate.step(&action).is_ok() || fell(&candidate);
        floor.step(&action);
        let slot = match k {
            25 => 0,
            100 => 1,
            _ => continue,
        };
        out.candidate[slot] = divergence(&candidate, &reference);
        out.floor[slot] = divergence(&floor, &reference);
    }
    Ok(out)
}

fn median(mut v: Vec<f32>) -> f32 {
    v.sort_by(f32::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn medians(rs: &[&Rollout], pick: impl Fn(&Rollout) -> Divergence) -> Divergence {
    Divergence {
        pelvis_m: median(rs.iter().map(|r| pick(r).pelvis_m).collect()),
        joints_rad: median(rs.iter().map(|r| pick(r).joints_rad).collect()),
    }
}

fn within(candidate: Divergence, floor: Divergence) -> bool {
    candidate.pelvis_m <= 2.0 * floor.pelvis_m + 0.01 && candidate.joints_rad <= 2.0 * floor.joints_rad + 0.01
}

/// Runs the study and returns one summary per skill.
pub fn study(args: &StepFidelityArgs) -> anyhow::Result<Vec<SkillFidelity>> {
    anyhow::ensure!(args.phases > 0, "--phases must be at least 1");
    let candidate_cfg = SimConfig { dt: args.dt, decimation: args.decimation, ..SimConfig::default() };
    candidate_cfg.validate()?;
    let control = args.dt * args.decimation as f32;
    anyhow::ensure!(
        (control - 0.02).abs() < 1e-6,
        "--dt × --decimation is {control} s; the policy runs at 50 Hz, so it must be 0.02 s"
    );
    let skills = SkillConfig::read(&args.skill_config)?;
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default())?;
    let assets = Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions::default())?;
    let mut per_skill: Vec<Vec<Rollout>> = (0..lib.skills().len()).map(|_| Vec::new()).collect();
    for (i, c) in lib.clips().iter().enumerate() {
        let usable = (lib.duration(i) - 2.0).max(0.0);
        for p in 0..args.phases {
            let t0 = usable * p as f32 / args.phases as f32;
            per_skill[c.skill].push(rollout(&model, &lib, i, t0, &candidate_cfg)?);
        }
    }
    Ok(lib
        .skills()
        .iter()
        .zip(&per_skill)
        .filter(|(_, r)| !r.is_empty())
        .map(|(skill, results)| {
            let rs: Vec<&Rollout> = results.iter().collect();
            let (c05, c2) = (medians(&rs, |r| r.candidate[0]), medians(&rs, |r| r.candidate[1]));
            let (f05, f2) = (medians(&rs, |r| r.floor[0]), medians(&rs, |r| r.floor[1]));
            let reference_failed = rs.iter().filter(|r| r.reference_failed).count();
            let candidate_failed = rs.iter().filter(|r| r.candidate_failed).count();
            SkillFidelity {
                skill: skill.name.clone(),
                rollouts: rs.len(),
                candidate_0_5s: c05,
                candidate_2s: c2,
                floor_0_5s: f05,
                floor_2s: f2,
                reference_failed,
                candidate_failed,
                passes: within(c05, f05) && within(c2, f2) && candidate_failed <= reference_failed,
            }
        })
        .collect())
}

/// Runs the study and prints the table (or JSON).
pub fn run(args: &StepFidelityArgs) -> anyhow::Result<()> {
    let summaries = study(args)?;
    if args.json {
        say!("{}", serde_json::to_string(&summaries)?);
        return Ok(());
    }
    say!(
        "candidate dt {} s × {} against 0.005 s × 4; medians of pelvis (m) / joint RMS (rad) differences",
        args.dt,
        args.decimation
    );
    say!(
        "| skill | rollouts | candidate 0.5 s | floor 0.5 s | candidate 2 s | floor 2 s | failed ref / cand | passes |"
    );
    say!("|---|---|---|---|---|---|---|---|");
    let d = |x: &Divergence| format!("{:.3} / {:.3}", x.pelvis_m, x.joints_rad);
    for s in &summaries {
        say!(
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} |",
            s.skill,
            s.rollouts,
            d(&s.candidate_0_5s),
            d(&s.floor_0_5s),
            d(&s.candidate_2s),
            d(&s.floor_2s),
            s.reference_failed,
            s.candidate_failed,
            if s.passes { "yes" } else { "no" }
        );
    }
    Ok(())
}
