//! `physhsi data step-fidelity <skill-yaml>`: does a coarser physics step, or another
//! integration of the same PD law, reproduce the release's 5 ms explicit law?
//!
//! For every clip and `--phases` start times, four worlds start from the same re-grounded
//! reference state (the clip's joint velocities, the synthesized chair or bed): the *reference*
//! (the release's law: explicit PD, `dt` 0.005 s × 4 substeps per 50 Hz control step), the
//! *candidate* (`--dt` × `--decimation` at the same control rate, `--pd-integration`), a *fine*
//! run of the release's law (`--fine-dt`, explicit, 1 ms by default: the continuous PD law the
//! robot's drivers approximate) and a *chaos floor* (the reference again with every joint of the
//! initial state moved by 1 mrad). All four track the clip open-loop: at each control step the PD
//! targets are the clip's joints at that time. After 0.5 s and 2 s each is compared: pelvis
//! position (m) and joint RMS (rad).
//!
//! Passing rule, at both horizons: the candidate is no further from the fine run than the
//! reference is, up to twice the floor plus 1 cm / 10 mrad (median over the rollouts), and it
//! falls or blows up no more often than the reference. The rule judges accuracy against the
//! fine run, not agreement with the reference, because the reference's own step error is
//! large: a 2.5 ms explicit step, closer to the continuous law by construction, differs from
//! the 5 ms reference by about as much as the coarse candidates do (`docs/simulation.md`), so
//! "agrees with the reference within its chaos" would reject a more accurate step. The floor is
//! the divergence a physically irrelevant perturbation already causes in these contact-rich
//! (often falling) motions; the absolute slack covers motions that stay put.

use super::check::world_at;
use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_motion::library::{LibraryOptions, MotionLib, MotionState};
use physhsi_motion::skills::SkillConfig;
use physhsi_sim::{G1Model, ModelOptions, PdIntegration, SimConfig, World};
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
    /// Candidate PD integration: `explicit` (the release's law) or `implicit` (backward Euler
    /// through rapier's joint springs).
    #[arg(long, default_value = "explicit")]
    pub pd_integration: PdIntegration,
    /// Physics step of the fine run of the release's law (s); 0.02 s must be a whole number of
    /// them.
    #[arg(long, default_value_t = 0.001)]
    pub fine_dt: f32,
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
    /// Candidate vs reference, after 0.5 s and 2 s (medians).
    pub candidate_vs_reference: [Divergence; 2],
    /// Candidate vs the fine run.
    pub candidate_vs_fine: [Divergence; 2],
    /// Reference vs the fine run (the release's own step error).
    pub reference_vs_fine: [Divergence; 2],
    /// Chaos floor (1 mrad perturbation) vs reference.
    pub floor: [Divergence; 2],
    /// Rollouts the reference fell in (pelvis < 0.3 m without an object) or blew up.
    pub reference_failed: usize,
    /// Rollouts the candidate fell in or blew up.
    pub candidate_failed: usize,
    /// The passing rule of the module documentation.
    pub passes: bool,
}

/// (0.5 s, 2 s) divergences of one rollout.
struct Rollout {
    candidate_vs_reference: [Divergence; 2],
    candidate_vs_fine: [Divergence; 2],
    reference_vs_fine: [Divergence; 2],
    floor: [Divergence; 2],
    reference_failed: bool,
    candidate_failed: bool,
}

fn divergence(a: &World, b: &World) -> Divergence {
    let (ra, rb) = (a.robot(), b.robot());
    let sq: f32 = ra.q.iter().zip(&rb.q).map(|(x, y)| (x - y).powi(2)).sum();
    Divergence { pelvis_m: (ra.root_pos - rb.root_pos).norm(), joints_rad: (sq / ra.q.len() as f32).sqrt() }
}

/// Tracks the clip open-loop in the four worlds for 2 s from `t0`.
fn rollout(
    model: &Arc<G1Model>,
    lib: &MotionLib,
    clip: usize,
    t0: f32,
    candidate_cfg: &SimConfig,
    fine_cfg: &SimConfig,
) -> anyhow::Result<Rollout> {
    let reference_cfg = SimConfig::default();
    let start = lib.state(clip, t0, true);
    let (mut reference, object) = world_at(model, &reference_cfg, &start, true)?;
    let (mut candidate, _) = world_at(model, candidate_cfg, &start, true)?;
    let (mut fine, _) = world_at(model, fine_cfg, &start, true)?;
    let mut nudged: MotionState = start.clone();
    nudged.joint_pos.iter_mut().for_each(|q| *q += 1e-3);
    let (mut floor, _) = world_at(model, &reference_cfg, &nudged, true)?;
    let control_dt = reference_cfg.dt * reference_cfg.decimation as f32;
    let duration = lib.duration(clip);
    let zero = [Divergence::default(); 2];
    let mut out = Rollout {
        candidate_vs_reference: zero,
        candidate_vs_fine: zero,
        reference_vs_fine: zero,
        floor: zero,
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
        fine.step(&action);
        floor.step(&action);
        let slot = match k {
            25 => 0,
            100 => 1,
            _ => continue,
        };
        out.candidate_vs_reference[slot] = divergence(&candidate, &reference);
        out.candidate_vs_fine[slot] = divergence(&candidate, &fine);
        out.reference_vs_fine[slot] = divergence(&reference, &fine);
        out.floor[slot] = divergence(&floor, &reference);
    }
    Ok(out)
}

/// A config with physics step `dt` at the 50 Hz control rate; the error names `flag`.
fn at_control_rate(base: SimConfig, dt: f32, flag: &str) -> anyhow::Result<SimConfig> {
    let substeps = (0.02 / dt).round();
    anyhow::ensure!(
        substeps >= 1.0 && (substeps * dt - 0.02).abs() < 1e-6,
        "{flag} {dt} s: the policy runs at 50 Hz, so 0.02 s must be a whole number of physics steps"
    );
    let cfg = SimConfig { dt, decimation: substeps as usize, ..base };
    cfg.validate()?;
    Ok(cfg)
}

fn median(mut v: Vec<f32>) -> f32 {
    v.sort_by(f32::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn medians(rs: &[Rollout], pick: impl Fn(&Rollout) -> [Divergence; 2]) -> [Divergence; 2] {
    std::array::from_fn(|h| Divergence {
        pelvis_m: median(rs.iter().map(|r| pick(r)[h].pelvis_m).collect()),
        joints_rad: median(rs.iter().map(|r| pick(r)[h].joints_rad).collect()),
    })
}

/// The passing rule of the module documentation at one horizon.
fn as_accurate(candidate_vs_fine: Divergence, reference_vs_fine: Divergence, floor: Divergence) -> bool {
    candidate_vs_fine.pelvis_m <= reference_vs_fine.pelvis_m + 2.0 * floor.pelvis_m + 0.01
        && candidate_vs_fine.joints_rad <= reference_vs_fine.joints_rad + 2.0 * floor.joints_rad + 0.01
}

/// Runs the study and returns one summary per skill.
pub fn study(args: &StepFidelityArgs) -> anyhow::Result<Vec<SkillFidelity>> {
    anyhow::ensure!(args.phases > 0, "--phases must be at least 1");
    let candidate_cfg = SimConfig {
        pd_integration: args.pd_integration,
        ..at_control_rate(SimConfig::default(), args.dt, "--dt")?
    };
    anyhow::ensure!(
        candidate_cfg.decimation == args.decimation,
        "--dt {} s × --decimation {} is not 0.02 s: the policy runs at 50 Hz",
        args.dt,
        args.decimation
    );
    let fine_cfg = at_control_rate(SimConfig::default(), args.fine_dt, "--fine-dt")?;
    let skills = SkillConfig::read(&args.skill_config)?;
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default())?;
    let assets = Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions::default())?;
    let mut per_skill: Vec<Vec<Rollout>> = (0..lib.skills().len()).map(|_| Vec::new()).collect();
    for (i, c) in lib.clips().iter().enumerate() {
        let usable = (lib.duration(i) - 2.0).max(0.0);
        for p in 0..args.phases {
            let t0 = usable * p as f32 / args.phases as f32;
            per_skill[c.skill].push(rollout(&model, &lib, i, t0, &candidate_cfg, &fine_cfg)?);
        }
    }
    Ok(lib
        .skills()
        .iter()
        .zip(&per_skill)
        .filter(|(_, r)| !r.is_empty())
        .map(|(skill, rs)| {
            let candidate_vs_fine = medians(rs, |r| r.candidate_vs_fine);
            let reference_vs_fine = medians(rs, |r| r.reference_vs_fine);
            let floor = medians(rs, |r| r.floor);
            let reference_failed = rs.iter().filter(|r| r.reference_failed).count();
            let candidate_failed = rs.iter().filter(|r| r.candidate_failed).count();
            let accurate = (0..2).all(|h| as_accurate(candidate_vs_fine[h], reference_vs_fine[h], floor[h]));
            SkillFidelity {
                skill: skill.name.clone(),
                rollouts: rs.len(),
                candidate_vs_reference: medians(rs, |r| r.candidate_vs_reference),
                candidate_vs_fine,
                reference_vs_fine,
                floor,
                reference_failed,
                candidate_failed,
                passes: accurate && candidate_failed <= reference_failed,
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
        "candidate dt {} s × {}, {:?} PD; reference: the release's 0.005 s × 4 explicit; fine: {} s explicit",
        args.dt,
        args.decimation,
        args.pd_integration,
        args.fine_dt
    );
    say!("medians of pelvis (m) / joint RMS (rad) differences after 0.5 s | 2 s");
    say!(
        "| skill | rollouts | candidate vs reference | candidate vs fine | reference vs fine | floor | failed ref / cand | passes |"
    );
    say!("|---|---|---|---|---|---|---|---|");
    let d = |x: &[Divergence; 2]| {
        format!(
            "{:.3} / {:.3} \\| {:.3} / {:.3}",
            x[0].pelvis_m, x[0].joints_rad, x[1].pelvis_m, x[1].joints_rad
        )
    };
    for s in &summaries {
        say!(
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} |",
            s.skill,
            s.rollouts,
            d(&s.candidate_vs_reference),
            d(&s.candidate_vs_fine),
            d(&s.reference_vs_fine),
            d(&s.floor),
            s.reference_failed,
            s.candidate_failed,
            if s.passes { "yes" } else { "no" }
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(pelvis_m: f32, joints_rad: f32) -> Divergence {
        Divergence { pelvis_m, joints_rad }
    }

    #[test]
    fn a_step_must_divide_the_control_period() {
        let fine = at_control_rate(SimConfig::default(), 0.001, "--fine-dt").unwrap();
        assert_eq!((fine.dt, fine.decimation), (0.001, 20));
        let e = at_control_rate(SimConfig::default(), 0.003, "--fine-dt").unwrap_err().to_string();
        assert!(e.contains("--fine-dt") && e.contains("0.003"), "{e}");
        assert!(at_control_rate(SimConfig::default(), 0.04, "--dt").is_err());
    }

    /// The rule in numbers (sitDown at 2 s): the release's law 0.041 m / 0.027 rad from the fine
    /// run, floor 0.012 m / 0.008 rad → bounds 0.041 + 2·0.012 + 0.01 = 0.075 m and
    /// 0.027 + 2·0.008 + 0.01 = 0.053 rad.
    #[test]
    fn the_candidate_may_be_as_far_from_the_fine_run_as_the_reference_plus_chaos_and_slack() {
        let (reference, floor) = (d(0.041, 0.027), d(0.012, 0.008));
        assert!(as_accurate(d(0.074, 0.052), reference, floor));
        assert!(!as_accurate(d(0.080, 0.049), reference, floor), "pelvis beyond 0.075 m");
        assert!(!as_accurate(d(0.05, 0.054), reference, floor), "joints beyond 0.053 rad");
    }
}
