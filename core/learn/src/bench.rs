//! `physhsi bench learn`: throughput of the learner at the paper's sizes (issue 4, item 8),
//! side by side with the PyTorch 2.15 CPU figures measured on this machine class.
//!
//! * PPO: actor 615 → [512, 256, 256] → 29, critic 700 → [512, 256, 256] → 2 (dual), ELU; one
//!   update over 98,304 samples (4096 envs × 24 steps), 5 epochs × 4 minibatches, L2C2 off.
//!   `ppo_samples_per_s` = samples × epochs / wall time.
//! * Discriminator: 610 → [512, 256, 256] → 1, ReLU; one update = 4096 policy + 4096 reference
//!   windows (forward, BCE, backward, penalty, Adam); `disc_*_samples_per_s` = 8192 × updates /
//!   wall time, with and without the gradient penalty.
//! * Actor batch-1 inference latency (median and p99 of single-observation forward passes).
//! * Off-policy: one update of the off-policy learner — a critic step of two C51 critics
//!   (101 atoms) with their targets and the target actor, then an actor step — at batch 1024,
//!   obs 615 / critic obs 700, 29 actions, critics [512, 256, 128], actor [256, 128]: the
//!   spec's cost-table row (PyTorch 2.15 CPU, 2 threads: 157 ms, not run side by side).
//! * The ceiling: the rate of the learner's own matrix product (`x·Wᵀ` on faer, blocked as in
//!   every layer) on the PPO minibatch's largest layer (24,576 × 615 → 512), and the PPO rate it
//!   would allow if every floating-point operation of the update's network passes ran at it
//!   with nothing else to do (`ppo_gemm_bound_samples_per_s`).
//!
//! Each thread count runs inside its own rayon pool of that size. With `--pytorch <python>` the
//! same updates run in PyTorch in the same invocation, right after ours
//! (`tools/pytorch/bench_learn.py`: the same sizes, epochs, minibatches, losses and optimizer on
//! random data, `torch.set_num_threads` per thread count), and the ratios are to those figures;
//! without it they are to the PyTorch 2.15 figures the issue quotes.

use std::collections::BTreeMap;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::activation::Activation;
use crate::adam::Adam;
use crate::config::{AmpConfig, CriticKind, LearnConfig, Profile};
use crate::discriminator::Discriminator;
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::losses::DiscObjective;
use crate::policy::ActorCritic;
use crate::ppo::{Learner, RolloutBatch};

/// Command-line arguments of `physhsi bench learn`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {
    /// Thread counts to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Also run the same updates in PyTorch with this Python interpreter (it needs `torch`), for
    /// side-by-side ratios.
    #[arg(long)]
    pub pytorch: Option<std::path::PathBuf>,
}

/// Results for one thread count.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThreadReport {
    /// PPO update throughput (sample-epochs per second).
    pub ppo_samples_per_s: f64,
    /// Discriminator update throughput with the gradient penalty.
    pub disc_gp_samples_per_s: f64,
    /// Discriminator update throughput without the penalty.
    pub disc_nogp_samples_per_s: f64,
    /// Actor batch-1 latency, median (µs).
    pub actor_b1_median_us: f64,
    /// Actor batch-1 latency, 99th percentile (µs).
    pub actor_b1_p99_us: f64,
    /// Rate of the learner's matrix product on the PPO minibatch's first actor layer (GFLOP/s).
    pub gemm_gflops: f64,
    /// Floating-point operations per PPO sample-epoch in the actor and critic passes (forward,
    /// weight gradients, input gradients of every layer but the first).
    pub ppo_flops_per_sample: f64,
    /// `gemm_gflops / ppo_flops_per_sample`: the PPO throughput if the whole update ran at the
    /// matrix product's rate.
    pub ppo_gemm_bound_samples_per_s: f64,
    /// One off-policy update (critic step + actor step) at the spec's sizes, milliseconds.
    pub off_policy_update_ms: f64,
}

/// PyTorch's figures for one thread count (`tools/pytorch/bench_learn.py`).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct TorchThreadReport {
    /// PPO update throughput (sample-epochs per second).
    pub ppo_samples_per_s: f64,
    /// Discriminator update throughput with the gradient penalty.
    pub disc_gp_samples_per_s: f64,
    /// Discriminator update throughput without the penalty.
    pub disc_nogp_samples_per_s: f64,
    /// Actor batch-1 latency, median (µs).
    pub actor_b1_median_us: f64,
    /// Actor batch-1 latency, 99th percentile (µs).
    pub actor_b1_p99_us: f64,
    /// One off-policy update, milliseconds.
    pub off_policy_update_ms: f64,
}

/// PyTorch's side of the benchmark.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct TorchReport {
    /// `torch.__version__`.
    pub torch: String,
    /// Results per thread count.
    pub threads: BTreeMap<String, TorchThreadReport>,
}

/// The whole report: `{"threads": {"1": {…}, "2": {…}}, "pytorch": {…} | null}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// Results per thread count.
    pub threads: BTreeMap<String, ThreadReport>,
    /// PyTorch's figures measured in the same invocation (with `--pytorch`).
    pub pytorch: Option<TorchReport>,
}

/// Benchmark sizes (the issue's sizes in [`Sizes::ISSUE`]; smaller ones for the module test).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sizes {
    envs: usize,
    steps: usize,
    actor_in: usize,
    critic_in: usize,
    actions: usize,
    disc_in: usize,
    disc_batch: usize,
    disc_updates: usize,
    latency_reps: usize,
    hidden: [usize; 3],
    off_policy_batch: usize,
    off_policy_updates: usize,
}

impl Sizes {
    /// Issue 4, item 8.
    pub(crate) const ISSUE: Sizes = Sizes {
        envs: 4096,
        steps: 24,
        actor_in: 615,
        critic_in: 700,
        actions: 29,
        disc_in: 610,
        disc_batch: 4096,
        disc_updates: 20,
        latency_reps: 5000,
        hidden: [512, 256, 256],
        off_policy_batch: 1024,
        off_policy_updates: 6,
    };
}

/// PyTorch 2.15 CPU, 2 threads: one off-policy update at the bench's sizes (spec
/// `learning_at_small_scale.md`, cost table), milliseconds.
const TORCH_OFF_POLICY_MS_2T: f64 = 157.0;

/// PyTorch 2.15 CPU figures for (1, 2) threads from the issue: PPO, disc with penalty, disc
/// without (midpoint of the stated range), actor batch-1 median (µs).
const TORCH: [(f64, f64); 4] =
    [(18_600.0, 34_700.0), (20_000.0, 39_000.0), (34_000.0, 64_000.0), (136.0, 56.0)];

/// Runs the benchmark at the issue's sizes for every requested thread count, then PyTorch's
/// side when asked for.
pub fn run(args: &BenchArgs) -> Result<BenchReport, LearnError> {
    let mut report = run_sizes(args, Sizes::ISSUE)?;
    if let Some(python) = &args.pytorch {
        report.pytorch = Some(pytorch_reference(python, &args.threads)?);
    }
    Ok(report)
}

/// The PyTorch script, found from this crate's folder (a source checkout).
const PYTORCH_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tools/pytorch/bench_learn.py");

/// Runs the PyTorch side for `threads` with `python`.
fn pytorch_reference(python: &std::path::Path, threads: &[usize]) -> Result<TorchReport, LearnError> {
    let bad = |why: String| LearnError::config("--pytorch", python.display(), &why);
    let list = threads.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    let out = std::process::Command::new(python)
        .arg(PYTORCH_SCRIPT)
        .args(["--threads", &list])
        .output()
        .map_err(|e| bad(format!("cannot run it: {e}")))?;
    if !out.status.success() {
        return Err(bad(format!(
            "{PYTORCH_SCRIPT} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        bad(format!("unreadable output of {PYTORCH_SCRIPT}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
    })
}

pub(crate) fn run_sizes(args: &BenchArgs, sizes: Sizes) -> Result<BenchReport, LearnError> {
    let mut threads = BTreeMap::new();
    for &t in &args.threads {
        if t == 0 {
            return Err(LearnError::config("--threads", 0, "expected thread counts ≥ 1"));
        }
        let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| {
            LearnError::config("--threads", t, &format!("could not build a thread pool: {e}"))
        })?;
        let report = pool.install(|| measure(sizes))?;
        tracing::info!(threads = t, ?report, "bench learn");
        threads.insert(t.to_string(), report);
    }
    Ok(BenchReport { threads, pytorch: None })
}

fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> Matrix {
    Matrix { rows, cols, data: (0..rows * cols).map(|_| rng.random_range(-1.0f32..1.0)).collect() }
}

fn measure(s: Sizes) -> Result<ThreadReport, LearnError> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut cfg = LearnConfig::for_profile(Profile::Paper);
    cfg.networks.actor_hidden = s.hidden.to_vec();
    cfg.networks.critic_hidden = s.hidden.to_vec();
    cfg.networks.critic = CriticKind::Dual;
    cfg.l2c2.enabled = false;
    let ac = ActorCritic::new(&cfg.networks, s.actor_in, s.critic_in, s.actions, &mut rng);
    let ppo_samples_per_s = ppo_throughput(&cfg, ac.clone(), s, &mut rng)?;
    let amp = AmpConfig {
        hidden: s.hidden.to_vec(),
        activation: Activation::Relu,
        objective: DiscObjective::Bce,
        ..cfg.amp.clone()
    };
    let gp = disc_throughput(&amp, s, 1.0, &mut rng)?;
    let nogp = disc_throughput(&amp, s, 0.0, &mut rng)?;
    let (median, p99) = actor_latency(&ac, s, &mut rng)?;
    let minibatch = s.envs * s.steps / cfg.ppo.minibatches.max(1);
    let gemm_gflops = gemm_rate(minibatch, s.actor_in, s.hidden[0], &mut rng);
    let ppo_flops_per_sample =
        mlp_train_flops(s.actor_in, &s.hidden, s.actions) + mlp_train_flops(s.critic_in, &s.hidden, 2);
    let off_policy_update_ms = off_policy_update(s, &mut rng)?;
    Ok(ThreadReport {
        off_policy_update_ms,
        ppo_samples_per_s,
        disc_gp_samples_per_s: gp,
        disc_nogp_samples_per_s: nogp,
        actor_b1_median_us: median,
        actor_b1_p99_us: p99,
        gemm_gflops,
        ppo_flops_per_sample,
        ppo_gemm_bound_samples_per_s: gemm_gflops * 1e9 / ppo_flops_per_sample,
    })
}

/// FLOPs per sample of one training pass through an MLP: forward, weight gradients and the
/// input gradient of every layer but the first (2 per multiply-add each).
fn mlp_train_flops(input: usize, hidden: &[usize], output: usize) -> f64 {
    let widths: Vec<usize> = std::iter::once(input).chain(hidden.iter().copied()).chain([output]).collect();
    let macs: Vec<f64> = widths.windows(2).map(|w| (w[0] * w[1]) as f64).collect();
    2.0 * (2.0 * macs.iter().sum::<f64>() + macs[1..].iter().sum::<f64>())
}

/// GFLOP/s of the layer forward product `x[n×inp]·wᵀ` (best of 3 timed repetitions).
fn gemm_rate(n: usize, inp: usize, out: usize, rng: &mut ChaCha8Rng) -> f64 {
    let x = random_matrix(rng, n, inp);
    let w = random_matrix(rng, out, inp);
    let mut dst = vec![0.0f32; n * out];
    crate::linalg::x_wt(&mut dst, &x.data, &w.data, n, inp, out, crate::linalg::Mode::Replace);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        crate::linalg::x_wt(&mut dst, &x.data, &w.data, n, inp, out, crate::linalg::Mode::Replace);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(&dst);
    2.0 * (n * inp * out) as f64 / best / 1e9
}

fn ppo_throughput(
    cfg: &LearnConfig,
    ac: ActorCritic,
    s: Sizes,
    rng: &mut ChaCha8Rng,
) -> Result<f64, LearnError> {
    let n = s.envs * s.steps;
    let actions = random_matrix(rng, n, s.actions);
    let means = random_matrix(rng, n, s.actions);
    let std = ac.effective_std();
    let log_probs =
        (0..n).map(|i| crate::losses::gaussian_log_prob(means.row(i), &std, actions.row(i))).collect();
    let batch = RolloutBatch {
        num_envs: s.envs,
        actor_obs: random_matrix(rng, n + s.envs, s.actor_in),
        critic_obs: random_matrix(rng, n + s.envs, s.critic_in),
        not_done: vec![1.0; n],
        actions,
        means,
        std,
        log_probs,
        values: random_matrix(rng, n, 2),
        returns: random_matrix(rng, n, 2),
        advantages: (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect(),
        amp: None,
        amp_valid: Vec::new(),
        reference: None,
        reference_weight: 0.0,
    };
    let mut learner = Learner::new(cfg, ac, None);
    let t0 = Instant::now();
    learner.update(cfg, &batch, None, None, rng)?;
    Ok((n * cfg.ppo.epochs) as f64 / t0.elapsed().as_secs_f64())
}

/// Milliseconds per off-policy update (critic step, then actor step) on random data.
fn off_policy_update(s: Sizes, rng: &mut ChaCha8Rng) -> Result<f64, LearnError> {
    use crate::offpolicy::{Batch, CriticHead, OffPolicyConfig, OffPolicyLearner};
    let cfg = OffPolicyConfig {
        actor_hidden: vec![s.hidden[1], s.hidden[2] / 2],
        critic_hidden: vec![s.hidden[0], s.hidden[1], s.hidden[2] / 2],
        head: CriticHead::Distributional { atoms: 101, v_min: -10.0, v_max: 40.0 },
        ..OffPolicyConfig::default()
    };
    let mut learner = OffPolicyLearner::new(&cfg, s.actor_in, s.critic_in, s.actions, None, (0.0, 0.0), rng);
    let b = s.off_policy_batch;
    let batch = Batch {
        actor_obs: random_matrix(rng, b, s.actor_in),
        critic_obs: random_matrix(rng, b, s.critic_in),
        actions: random_matrix(rng, b, s.actions),
        returns: (0..b).map(|_| rng.random_range(0.0f32..1.0)).collect(),
        discounts: vec![0.97; b],
        next_actor_obs: random_matrix(rng, b, s.actor_in),
        next_critic_obs: random_matrix(rng, b, s.critic_in),
    };
    learner.critic_step(&cfg, &batch, rng)?;
    let t0 = Instant::now();
    for _ in 0..s.off_policy_updates {
        learner.critic_step(&cfg, &batch, rng)?;
        learner.actor_step(&cfg, &batch)?;
    }
    Ok(t0.elapsed().as_secs_f64() * 1e3 / s.off_policy_updates as f64)
}

fn disc_throughput(amp: &AmpConfig, s: Sizes, w_gp: f32, rng: &mut ChaCha8Rng) -> Result<f64, LearnError> {
    let mut disc = Discriminator::new(amp, s.disc_in, rng);
    disc.grad_penalty = w_gp;
    let expert = random_matrix(rng, s.disc_batch, s.disc_in);
    let policy = random_matrix(rng, s.disc_batch, s.disc_in);
    let mut adam = Adam::new(disc.net.num_params(), 0.0);
    let mut grad = vec![0.0f32; disc.net.num_params()];
    let t0 = Instant::now();
    for _ in 0..s.disc_updates {
        grad.iter_mut().for_each(|g| *g = 0.0);
        disc.loss_and_grad(expert.clone(), policy.clone(), &mut grad)?;
        adam.step(disc.net.params_mut(), &grad, 1e-4);
    }
    Ok((2 * s.disc_batch * s.disc_updates) as f64 / t0.elapsed().as_secs_f64())
}

fn actor_latency(ac: &ActorCritic, s: Sizes, rng: &mut ChaCha8Rng) -> Result<(f64, f64), LearnError> {
    let obs = random_matrix(rng, 1, s.actor_in);
    for _ in 0..s.latency_reps / 10 {
        ac.act_deterministic(&obs)?;
    }
    let mut us = Vec::with_capacity(s.latency_reps);
    for _ in 0..s.latency_reps {
        let t0 = Instant::now();
        let a = ac.act_deterministic(&obs)?;
        us.push(t0.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(a);
    }
    us.sort_by(f64::total_cmp);
    let at = |q: f64| us[((us.len() - 1) as f64 * q).round() as usize];
    Ok((at(0.5), at(0.99)))
}

impl BenchReport {
    /// PyTorch's figures for thread count `t`: measured side by side when present, else the
    /// issue's quoted ones (1 and 2 threads only), with a label saying which.
    fn torch_for(&self, t: &str) -> Option<(TorchThreadReport, &'static str)> {
        if let Some(measured) = self.pytorch.as_ref().and_then(|p| p.threads.get(t)) {
            return Some((measured.clone(), "PyTorch"));
        }
        let pick = |pair: (f64, f64)| match t {
            "1" => Some(pair.0),
            "2" => Some(pair.1),
            _ => None,
        };
        Some((
            TorchThreadReport {
                ppo_samples_per_s: pick(TORCH[0])?,
                disc_gp_samples_per_s: pick(TORCH[1])?,
                disc_nogp_samples_per_s: pick(TORCH[2])?,
                actor_b1_median_us: pick(TORCH[3])?,
                actor_b1_p99_us: f64::NAN,
                off_policy_update_ms: if t == "2" { TORCH_OFF_POLICY_MS_2T } else { f64::NAN },
            },
            "PyTorch (quoted)",
        ))
    }
}

impl std::fmt::Display for BenchReport {
    /// A table with the ratio to PyTorch per line (> 1 = faster; for times, PyTorch / ours):
    /// to the figures measured in the same run with `--pytorch`, else to the issue's quoted ones.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(p) = &self.pytorch {
            writeln!(f, "PyTorch {} measured in the same run", p.torch)?;
        }
        writeln!(
            f,
            "| threads | PPO samples/s | disc+GP samples/s | disc samples/s | actor b1 median µs | actor b1 p99 µs | GEMM GFLOP/s | PPO bound at GEMM rate | off-policy update ms |"
        )?;
        writeln!(f, "|---|---|---|---|---|---|---|---|---|")?;
        for (t, r) in &self.threads {
            let torch = self.torch_for(t);
            let ratio = |v: f64, pick: fn(&TorchThreadReport) -> f64, inverse: bool| match &torch {
                Some((b, label)) if pick(b).is_finite() => {
                    let b = pick(b);
                    format!(" ({:.2}× {label})", if inverse { b / v } else { v / b })
                }
                _ => String::new(),
            };
            writeln!(
                f,
                "| {t} | {:.0}{} | {:.0}{} | {:.0}{} | {:.1}{} | {:.1}{} | {:.1} | {:.0}{} | {:.1}{} |",
                r.ppo_samples_per_s,
                ratio(r.ppo_samples_per_s, |b| b.ppo_samples_per_s, false),
                r.disc_gp_samples_per_s,
                ratio(r.disc_gp_samples_per_s, |b| b.disc_gp_samples_per_s, false),
                r.disc_nogp_samples_per_s,
                ratio(r.disc_nogp_samples_per_s, |b| b.disc_nogp_samples_per_s, false),
                r.actor_b1_median_us,
                ratio(r.actor_b1_median_us, |b| b.actor_b1_median_us, true),
                r.actor_b1_p99_us,
                ratio(r.actor_b1_p99_us, |b| b.actor_b1_p99_us, true),
                r.gemm_gflops,
                r.ppo_gemm_bound_samples_per_s,
                ratio(r.ppo_gemm_bound_samples_per_s, |b| b.ppo_samples_per_s, false),
                r.off_policy_update_ms,
                ratio(r.off_policy_update_ms, |b| b.off_policy_update_ms, true)
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report has one entry per thread count, in the JSON shape the CLI prints.
    #[test]
    fn small_bench_reports_every_thread_count_in_the_documented_shape() {
        let sizes = Sizes {
            envs: 16,
            steps: 4,
            actor_in: 9,
            critic_in: 11,
            actions: 3,
            disc_in: 7,
            disc_batch: 16,
            disc_updates: 2,
            latency_reps: 20,
            hidden: [16, 8, 8],
            off_policy_batch: 8,
            off_policy_updates: 2,
        };
        let args = BenchArgs { threads: vec![1, 2], json: true, pytorch: None };
        let report = run_sizes(&args, sizes).unwrap();
        let json = serde_json::to_value(&report).unwrap();
        for t in ["1", "2"] {
            let r = &json["threads"][t];
            for key in [
                "ppo_samples_per_s",
                "disc_gp_samples_per_s",
                "disc_nogp_samples_per_s",
                "actor_b1_median_us",
                "actor_b1_p99_us",
                "gemm_gflops",
                "ppo_gemm_bound_samples_per_s",
                "off_policy_update_ms",
            ] {
                assert!(r[key].as_f64().is_some_and(|v| v > 0.0), "{t}/{key}: {r}");
            }
        }
        assert!(report.to_string().contains("× PyTorch"));
        // 9 → [16, 8, 8] → 3 and 11 → [16, 8, 8] → 2: forward 144+128+64+24 and 176+128+64+16
        // multiply-adds, twice for the weight gradients, once more without the first layer.
        let flops = 2.0 * (2.0 * 360.0 + 216.0) + 2.0 * (2.0 * 384.0 + 208.0);
        assert_eq!(json["threads"]["1"]["ppo_flops_per_sample"].as_f64(), Some(flops));
        assert!(run_sizes(&BenchArgs { threads: vec![0], json: false, pytorch: None }, sizes).is_err());
        // Side by side, the ratios are to the measured figures: PyTorch at half our PPO rate
        // reads 2.00×, at twice our off-policy time 2.00× too.
        let mut side = report.clone();
        let ours = &report.threads["1"];
        let torch = TorchThreadReport {
            ppo_samples_per_s: ours.ppo_samples_per_s / 2.0,
            disc_gp_samples_per_s: ours.disc_gp_samples_per_s,
            disc_nogp_samples_per_s: ours.disc_nogp_samples_per_s,
            actor_b1_median_us: ours.actor_b1_median_us,
            actor_b1_p99_us: ours.actor_b1_p99_us,
            off_policy_update_ms: ours.off_policy_update_ms * 2.0,
        };
        side.pytorch =
            Some(TorchReport { torch: "test".into(), threads: BTreeMap::from([("1".into(), torch)]) });
        let table = side.to_string();
        let line = table.lines().find(|l| l.starts_with("| 1 |")).unwrap();
        assert_eq!(line.matches("(2.00× PyTorch)").count(), 2, "{line}");
        assert!(!line.contains("quoted"), "{line}");
        assert!(table.lines().find(|l| l.starts_with("| 2 |")).unwrap().contains("(quoted)"));
    }
}
