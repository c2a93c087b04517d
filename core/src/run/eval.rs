//! `physhsi run <task> --mode eval`: the paper's success protocol with honest statistics.
//!
//! For each of `seeds` seeds, `episodes` episodes are run with the deterministic policy (an
//! [`InferencePolicy`]: a policy file or either learner's checkpoint). An episode's outcome is
//! the task's success test ([`crate::task::TaskEnv::success`]) on its final state (for
//! sit_down: seated and aligned when the episode ends).
//! Reported: success rate mean ± std over seeds with a 95 % interval (Student t over seeds),
//! mean episode length, a histogram of end reasons, and three naturalness measures:
//! - `disc_feature_nn_distance`: mean distance from each policy discriminator window to its
//!   nearest reference window, in reference-normalized feature units per dimension; the same
//!   measure between two disjoint reference samples is reported beside it as the floor;
//! - `foot_sliding_m_per_s`: mean horizontal speed of a foot while it bears more than 50 N;
//! - `joint_jerk_rad_per_s3`: RMS third time-derivative of the joint angles.
//!
//! The task's per-step info values are averaged over every step and, for the groupings the task
//! declares, per bin ([`super::info_stats`]). The stages the task flags in its info
//! ([`Task::stage_successes`], e.g. carry_box's pick-up) are reported as rates like the success
//! rate: per seed over the graded episodes, with their mean, spread and interval.
//!
//! The first envs of the first seed are recorded to MCAP (Foxglove scene and the per-step reward
//! audit, [`crate::env::audit`]).

use super::info_stats::{BinnedInfo, InfoStats};
use super::trajectories::{Trajectory, to_object_frame, yaw_of};
use super::{RunSettings, build_task};

/// Episodes of the first seed drawn in `trajectories.png`.
const MAX_TRAJECTORIES: usize = 100;

/// The task object of an episode whose path is drawn (the first shown scene object): where it
/// was at the episode's first step, its heading, the half length and width of its footprint,
/// where it went (a carried box moves), and where the other scene objects were at the start.
#[derive(Debug, Clone)]
struct EpisodeObject {
    pos: physhsi_math::Vec3,
    yaw: f32,
    footprint: (f32, f32),
    path: Vec<physhsi_math::Vec3>,
    others: Vec<physhsi_math::Vec3>,
}

/// Scene objects whose centre lies below this height are parked out of the scene (a hidden
/// platform), not drawn.
const PARKED_BELOW_M: f32 = -1.0;
use crate::task::Task;
use physhsi_assets::Assets;
use physhsi_learn::env::VecEnv;
use physhsi_learn::inference::InferencePolicy;
use physhsi_learn::linalg::Matrix;
use rand::SeedableRng;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct EvalPlan {
    /// The checkpoint.
    pub checkpoint: PathBuf,
    /// Episodes per seed.
    pub episodes: usize,
    /// Number of seeds.
    pub seeds: usize,
    /// Scene distribution name, written into the report (the task reads it from its config).
    pub scenes: String,
    /// Where episodes start (`default`: the paper's protocol; `reference`: clip states), written
    /// into the report.
    pub starts: String,
    /// Output folder for the reports, the trajectory picture and the recording.
    pub out_dir: PathBuf,
    /// Record the first envs of the first seed (scene and per-step reward audit).
    pub record: Option<super::train::RecordPlan>,
}

/// Naturalness measures (see the module doc).
#[derive(Debug, Clone, Serialize)]
pub struct Naturalness {
    /// Policy windows to nearest reference window.
    pub disc_feature_nn_distance: Option<f32>,
    /// The same between two reference samples (what a perfect imitator would score).
    pub disc_feature_nn_distance_reference: Option<f32>,
    /// Foot sliding.
    pub foot_sliding_m_per_s: f32,
    /// Joint jerk.
    pub joint_jerk_rad_per_s3: f32,
}

/// The rate of one stage the task flags ([`Task::stage_successes`]), over the graded episodes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageRate {
    /// Mean over seeds.
    pub mean: f32,
    /// Standard deviation of the per-seed rates.
    pub std: f32,
    /// 95 % interval of the mean.
    pub ci95: [f32; 2],
    /// Per-seed rates.
    pub per_seed: Vec<f32>,
}

/// The evaluation report (`eval.json`, `eval.md`).
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Task name.
    pub task: String,
    /// Checkpoint evaluated.
    pub checkpoint: String,
    /// Episodes per seed.
    pub episodes: usize,
    /// Seeds.
    pub seeds: usize,
    /// Scene distribution.
    pub scenes: String,
    /// Where episodes started.
    pub starts: String,
    /// Mean success rate over seeds.
    pub success_rate_mean: f32,
    /// Standard deviation of the per-seed success rates.
    pub success_rate_std: f32,
    /// 95 % interval of the mean (t distribution over seeds).
    pub success_rate_ci95: [f32; 2],
    /// Per-seed success rates.
    pub success_rate_per_seed: Vec<f32>,
    /// The rate of each stage the task flags ([`Task::stage_successes`]), e.g. carry_box's
    /// `picked_up`.
    pub stage_success_rates: BTreeMap<String, StageRate>,
    /// Mean episode length (s).
    pub mean_episode_length_s: f32,
    /// How episodes ended.
    pub end_reasons: BTreeMap<String, usize>,
    /// Episodes the task's success test graded (0 for a task without one, such as
    /// command-following locomotion: its success fields then say nothing).
    pub graded_episodes: usize,
    /// Episodes ended by the task's termination test (a fall: tilt, a low pelvis, …), per
    /// minute of evaluated time.
    pub terminations_per_minute: f32,
    /// The mean over every evaluated step of each per-step info value the task reports (e.g.
    /// a command-following task's velocity-tracking errors).
    pub info_means: BTreeMap<String, f32>,
    /// The task's groupings of the steps ([`Task::info_bins`]) with their per-bin means.
    pub info_binned: Vec<BinnedInfo>,
    /// Naturalness.
    pub naturalness: Naturalness,
    /// Physics blow-ups during evaluation.
    pub blowups: u64,
    /// Episodes that started from a reference state (0 under the paper's protocol).
    pub reference_start_episodes: usize,
}

fn t95(n: usize) -> f32 {
    const T: [f32; 10] = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228];
    if n < 2 { f32::NAN } else { T.get(n - 2).copied().unwrap_or(1.96) }
}

/// Mean, standard deviation (n − 1) and 95 % interval of the mean.
pub fn mean_std_ci(xs: &[f32]) -> (f32, f32, [f32; 2]) {
    let n = xs.len();
    let mean = xs.iter().sum::<f32>() / n.max(1) as f32;
    if n < 2 {
        return (mean, 0.0, [mean, mean]);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / (n - 1) as f32;
    let std = var.sqrt();
    let half = t95(n) * std / (n as f32).sqrt();
    (mean, std, [(mean - half).max(0.0), (mean + half).min(1.0)])
}

/// Mean nearest-neighbour distance from rows of `a` to rows of `b`, after normalizing every
/// column by `b`'s mean and standard deviation, divided by √dim.
pub fn nn_distance(a: &Matrix, b: &Matrix) -> f32 {
    let d = b.cols;
    let mut mean = vec![0.0f32; d];
    let mut var = vec![0.0f32; d];
    for r in 0..b.rows {
        for (m, v) in mean.iter_mut().zip(b.row(r)) {
            *m += v / b.rows as f32;
        }
    }
    for r in 0..b.rows {
        for ((s, v), m) in var.iter_mut().zip(b.row(r)).zip(&mean) {
            *s += (v - m).powi(2) / b.rows as f32;
        }
    }
    let sd: Vec<f32> = var.iter().map(|v| v.sqrt().max(1e-3)).collect();
    let norm =
        |row: &[f32]| -> Vec<f32> { row.iter().zip(&mean).zip(&sd).map(|((v, m), s)| (v - m) / s).collect() };
    let bn: Vec<Vec<f32>> = (0..b.rows).map(|r| norm(b.row(r))).collect();
    let total: f32 = (0..a.rows)
        .map(|r| {
            let x = norm(a.row(r));
            bn.iter()
                .map(|y| x.iter().zip(y).map(|(p, q)| (p - q).powi(2)).sum::<f32>())
                .fold(f32::INFINITY, f32::min)
                .sqrt()
        })
        .sum();
    total / a.rows.max(1) as f32 / (d as f32).sqrt()
}

/// Runs the protocol and writes `eval.json` and `eval.md` into the output folder.
pub fn evaluate(
    task: &dyn Task,
    task_name: &str,
    mut settings: RunSettings,
    assets: &Assets,
    plan: &EvalPlan,
) -> anyhow::Result<EvalReport> {
    anyhow::ensure!(plan.episodes > 0 && plan.seeds > 0, "--episodes and --seeds must be at least 1");
    let policy = InferencePolicy::load(&plan.checkpoint)?;
    std::fs::create_dir_all(&plan.out_dir)?;
    settings.env.num_envs = settings.env.num_envs.min(plan.episodes).max(1);
    if settings.env.reference_max_pelvis_error > 0.0 {
        // The protocol ends episodes by the task's terminations and the time limit only; ending
        // those that stray from a reference clip is a training shaping.
        tracing::info!(
            limit = settings.env.reference_max_pelvis_error,
            "evaluation ignores env.reference_max_pelvis_error"
        );
        settings.env.reference_max_pelvis_error = 0.0;
    }
    let mut per_seed = Vec::new();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let (mut steps_total, mut episodes_total) = (0u64, 0usize);
    let mut policy_windows: Vec<f32> = Vec::new();
    let mut amp_dim = 0;
    let (mut slide_sum, mut slide_n) = (0.0f64, 0u64);
    let (mut jerk_sum, mut jerk_n) = (0.0f64, 0u64);
    let mut blowups = 0;
    let mut reference_start_episodes = 0;
    let mut expert_windows = None;
    let mut trajectories: Vec<Trajectory> = Vec::new();
    let (mut graded, mut terminations) = (0usize, 0usize);
    let mut info_names: Vec<String> = Vec::new();
    let mut info_stats: Option<InfoStats> = None;
    let stage_names = task.stage_successes();
    let mut stage_per_seed: Vec<Vec<f32>> = vec![Vec::new(); stage_names.len()];
    // Env 0's first episode of seed 0, one info row per step, for `info_traces.png`.
    let (mut trace, mut tracing_env0): (Vec<Vec<f32>>, bool) = (Vec::new(), true);
    let bar = std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
        let b = indicatif::ProgressBar::new((plan.seeds * plan.episodes) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} episodes {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    for seed in 0..plan.seeds {
        let mut built = build_task(task, &mut settings, assets)?;
        let differ = policy.spec.layout_differences(&built.env.spec());
        anyhow::ensure!(
            differ.is_empty(),
            "checkpoint {} was trained on another layout than {task_name} builds now: its {} differ",
            plan.checkpoint.display(),
            differ.join(", ")
        );
        if let (0, Some(r)) = (seed, &plan.record) {
            r.start(&mut built.env, &settings)?;
        }
        let seed_value = settings.learn.seed.wrapping_add(1000 + seed as u64);
        let mut obs = built.env.reset(seed_value)?;
        let n = built.env.num_envs();
        let dt = policy.spec.dt;
        let mut q_hist: Vec<Vec<[f32; 29]>> = vec![Vec::new(); n];
        let mut prev_feet: Vec<Option<[physhsi_math::Vec3; 2]>> = vec![None; n];
        let mut paths: Vec<Vec<physhsi_math::Vec3>> = vec![Vec::new(); n];
        let mut objects: Vec<Option<EpisodeObject>> = vec![None; n];
        let (mut done_eps, mut successes) = (0usize, 0usize);
        let (mut seed_graded, mut stages_reached) = (0usize, vec![0usize; stage_names.len()]);
        let stage_columns: Vec<usize> = stage_names
            .iter()
            .map(|name| {
                built.env.spec().info_names.iter().position(|n| n == name).ok_or_else(|| {
                    anyhow::anyhow!("{task_name}: stage `{name}` is not one of its info values")
                })
            })
            .collect::<anyhow::Result<_>>()?;
        let mut guard = 0u64;
        while done_eps < plan.episodes {
            guard += 1;
            anyhow::ensure!(guard < 10_000_000, "evaluation did not finish");
            let actions = policy.act(&obs.actor)?;
            let out = built.env.step(&actions)?;
            let stats = match &mut info_stats {
                Some(stats) => stats,
                None => {
                    info_names = built.env.spec().info_names.clone();
                    info_stats.insert(InfoStats::new(task_name, &info_names, &task.info_bins())?)
                }
            };
            for i in 0..n {
                stats.add(out.info.row(i));
            }
            if seed == 0 && tracing_env0 {
                trace.push(out.info.row(0).to_vec());
                tracing_env0 = !built.env.last_episode_ends().iter().any(|e| e.env == 0);
            }
            if let Some(amp) = &out.amp {
                amp_dim = amp.cols;
                if guard.is_multiple_of(10) && policy_windows.len() < 512 * amp.cols {
                    policy_windows.extend_from_slice(amp.row((guard as usize / 10) % n));
                }
            }
            let ended: Vec<usize> = built.env.last_episode_ends().iter().map(|e| e.env).collect();
            for i in 0..n {
                let Some(s) = built.env.snapshot(i) else { continue };
                // Snapshots of envs that just ended already show their next episode.
                if seed == 0 && trajectories.len() < MAX_TRAJECTORIES && !ended.contains(&i) {
                    paths[i].push(s.base.pos);
                    if let Some(o) = s.objects.iter().find(|o| o.enabled) {
                        let episode = objects[i].get_or_insert_with(|| EpisodeObject {
                            pos: o.pose.pos,
                            yaw: yaw_of(&o.pose.rot),
                            footprint: (o.half_extents.x, o.half_extents.y),
                            path: Vec::new(),
                            others: s
                                .objects
                                .iter()
                                .filter(|x| x.name != o.name && x.pose.pos.z > PARKED_BELOW_M)
                                .map(|x| x.pose.pos)
                                .collect(),
                        });
                        episode.path.push(o.pose.pos);
                    }
                }
                let feet = [
                    (s.links.left_foot.pos, s.contacts.left_foot),
                    (s.links.right_foot.pos, s.contacts.right_foot),
                ];
                if let Some(prev) = prev_feet[i] {
                    for (k, (pos, force)) in feet.iter().enumerate() {
                        if *force > 50.0 {
                            slide_sum += ((pos - prev[k]).xy().norm() / dt) as f64;
                            slide_n += 1;
                        }
                    }
                }
                prev_feet[i] = Some([feet[0].0, feet[1].0]);
                let h = &mut q_hist[i];
                h.push(s.q);
                if h.len() > 4 {
                    h.remove(0);
                }
                if h.len() == 4 {
                    for (((a, b), c), d) in h[3].iter().zip(&h[2]).zip(&h[1]).zip(&h[0]) {
                        let d3 = (a - 3.0 * b + 3.0 * c - d) / dt.powi(3);
                        jerk_sum += (d3 as f64).powi(2);
                        jerk_n += 1;
                    }
                }
            }
            for end in built.env.last_episode_ends() {
                if done_eps >= plan.episodes {
                    break;
                }
                q_hist[end.env].clear();
                let success = end.success == Some(true);
                let path = std::mem::take(&mut paths[end.env]);
                if let (true, Some(object), false) = (
                    seed == 0 && trajectories.len() < MAX_TRAJECTORIES,
                    objects[end.env].take(),
                    path.is_empty(),
                ) {
                    trajectories.push(Trajectory {
                        points: to_object_frame(&path, &object.pos, object.yaw),
                        success,
                        footprint: object.footprint,
                        object_points: to_object_frame(&object.path, &object.pos, object.yaw),
                        marks: to_object_frame(&object.others, &object.pos, object.yaw),
                    });
                }
                prev_feet[end.env] = None;
                done_eps += 1;
                if let Some(b) = &bar {
                    b.inc(1);
                    b.set_message(format!("seed {seed}: {successes} successes"));
                }
                steps_total += end.steps as u64;
                reference_start_episodes += usize::from(end.reference_start);
                *reasons.entry(end.reason.to_string()).or_default() += 1;
                graded += usize::from(end.success.is_some());
                if end.success.is_some() {
                    seed_graded += 1;
                    for (reached, &col) in stages_reached.iter_mut().zip(&stage_columns) {
                        *reached += usize::from(end.info.get(col).is_some_and(|v| *v >= 0.5));
                    }
                }
                terminations += usize::from(end.terminated());
                if success {
                    successes += 1;
                }
            }
            obs = out.obs;
        }
        if let Some(done) = built.env.finish_recording()? {
            tracing::info!(path = %done.path.display(), messages = done.message_count, "recording written");
        }
        episodes_total += done_eps;
        blowups += built.env.blowups();
        per_seed.push(successes as f32 / done_eps as f32);
        for (rates, reached) in stage_per_seed.iter_mut().zip(&stages_reached) {
            rates.push(*reached as f32 / seed_graded.max(1) as f32);
        }
        if expert_windows.is_none()
            && let Some(mut expert) = built.expert.take()
        {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed_value);
            expert_windows = Some((expert.sample(2048, &mut rng)?, expert.sample(256, &mut rng)?));
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (mean, std, ci) = mean_std_ci(&per_seed);
    let (nn, nn_ref) = match (&expert_windows, amp_dim) {
        (Some((reference, held_out)), d) if d > 0 && !policy_windows.is_empty() => {
            let policy =
                Matrix::from_vec(policy_windows.len() / d, d, policy_windows.clone(), "policy windows")?;
            (Some(nn_distance(&policy, reference)), Some(nn_distance(held_out, reference)))
        }
        _ => (None, None),
    };
    let report = EvalReport {
        task: task_name.to_string(),
        checkpoint: plan.checkpoint.display().to_string(),
        episodes: plan.episodes,
        seeds: plan.seeds,
        scenes: plan.scenes.clone(),
        starts: plan.starts.clone(),
        success_rate_mean: mean,
        success_rate_std: std,
        success_rate_ci95: ci,
        success_rate_per_seed: per_seed,
        stage_success_rates: stage_names
            .iter()
            .zip(stage_per_seed)
            .map(|(name, rates)| {
                let (mean, std, ci95) = mean_std_ci(&rates);
                (name.clone(), StageRate { mean, std, ci95, per_seed: rates })
            })
            .collect(),
        mean_episode_length_s: steps_total as f32 * policy.spec.dt / episodes_total.max(1) as f32,
        end_reasons: reasons,
        graded_episodes: graded,
        terminations_per_minute: terminations as f32 / (steps_total as f32 * policy.spec.dt / 60.0).max(1e-9),
        info_means: info_stats.as_ref().map(InfoStats::means).unwrap_or_default(),
        info_binned: info_stats.as_ref().map(InfoStats::binned).unwrap_or_default(),
        naturalness: Naturalness {
            disc_feature_nn_distance: nn,
            disc_feature_nn_distance_reference: nn_ref,
            foot_sliding_m_per_s: if slide_n > 0 { (slide_sum / slide_n as f64) as f32 } else { 0.0 },
            joint_jerk_rad_per_s3: if jerk_n > 0 { (jerk_sum / jerk_n as f64).sqrt() as f32 } else { 0.0 },
        },
        blowups,
        reference_start_episodes,
    };
    if !trajectories.is_empty() {
        let title = format!(
            "{task_name}: {} episodes, scenes {}, starts {}",
            trajectories.len(),
            plan.scenes,
            plan.starts
        );
        super::trajectories::plot(&plan.out_dir.join("trajectories.png"), &title, &trajectories)?;
    }
    let panels = super::info_traces::panels(&info_names, &[crate::env::BLOW_UP]);
    if !panels.is_empty() && trace.len() > 1 {
        let commands = panels.iter().any(|p| p.command.is_some());
        let title = format!(
            "{task_name}: info values of one episode{}",
            if commands { " (dashed: the command)" } else { "" }
        );
        super::info_traces::plot(
            &plan.out_dir.join("info_traces.png"),
            &title,
            &panels,
            policy.spec.dt,
            &trace,
        )?;
    }
    physhsi_files::write_atomic(
        &plan.out_dir.join("eval.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    physhsi_files::write_atomic(&plan.out_dir.join("eval.md"), markdown(&report).as_bytes())?;
    Ok(report)
}

fn markdown(r: &EvalReport) -> String {
    let mut s = format!(
        "# Evaluation of `{}`\n\ncheckpoint `{}`, {} seeds × {} episodes, scenes `{}`, starts `{}`\n\n",
        r.task, r.checkpoint, r.seeds, r.episodes, r.scenes, r.starts
    );
    s += &if r.graded_episodes > 0 {
        format!(
            "- success rate: **{:.1} % ± {:.1} %** (95 % interval {:.1}–{:.1} %)\n",
            100.0 * r.success_rate_mean,
            100.0 * r.success_rate_std,
            100.0 * r.success_rate_ci95[0],
            100.0 * r.success_rate_ci95[1],
        )
    } else {
        "- success rate: the task has no success test\n".to_string()
    };
    for (name, rate) in &r.stage_success_rates {
        s += &format!(
            "- stage `{name}` reached: {:.1} % ± {:.1} % (95 % interval {:.1}–{:.1} %)\n",
            100.0 * rate.mean,
            100.0 * rate.std,
            100.0 * rate.ci95[0],
            100.0 * rate.ci95[1],
        );
    }
    s += &format!(
        "- mean episode length: {:.2} s\n- terminations (falls) per minute: {:.2}\n- blow-ups: {}\n",
        r.mean_episode_length_s, r.terminations_per_minute, r.blowups
    );
    for (k, v) in &r.info_means {
        s += &format!("- mean {k}: {v:.3}\n");
    }
    for g in &r.info_binned {
        s += &binned_table(g);
    }
    s += "\n";
    s += "| end reason | episodes |\n|---|---|\n";
    for (k, v) in &r.end_reasons {
        s += &format!("| {k} | {v} |\n");
    }
    s
}

/// A grouping as a markdown table: one row per bin, one column per averaged value.
fn binned_table(g: &BinnedInfo) -> String {
    let values: Vec<&String> = g
        .bins
        .iter()
        .flat_map(|b| b.means.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut s = format!("\n| {} bin | steps |", g.by);
    for v in &values {
        s += &format!(" mean {v} |");
    }
    s += &format!("\n|---|---|{}\n", "---|".repeat(values.len()));
    for b in &g.bins {
        s += &format!("| [{}, {}] | {} |", b.range[0], b.range[1], b.steps);
        for v in &values {
            s += &b.means.get(*v).map_or(" – |".to_string(), |m| format!(" {m:.3} |"));
        }
        s += "\n";
    }
    if g.outside_steps > 0 {
        s += &format!("\n{} steps lay outside every {} bin.\n", g.outside_steps, g.by);
    }
    s
}
