//! The generic task environment: N simulated worlds joined to a task, stepped in parallel, seen
//! by the learner through [`physhsi_learn::env::VecEnv`].
//!
//! Each env owns its world, the task's per-env state and a random stream derived from the run
//! seed and the env index (ChaCha8 stream = index), so results do not depend on the number of
//! threads. Blow-ups (a world reporting NaN or absurd states) truncate the episode with reason
//! `blow_up` (bootstrapped, not a termination), give no reward and an invalid discriminator
//! window, are counted, and the env is reset.

mod amp;
pub mod audit;
mod capture;
mod config;
mod expert;
mod slot;
pub(crate) use slot::Perceived;

/// The reset helpers live with the task API ([`crate::task::reset`]); re-exported here for task
/// crates written against the earlier layout.
pub use crate::task::reset::{ResetConfig, default_state, reference_state};
pub use amp::frame_features;
pub use capture::{StepMemory, capture, remember};
pub use config::{AssistConfig, EnvConfig, HarnessShare, MAX_DAMPING_TIMES_DT, MAX_LINEAR_DAMPING_TIMES_DT};
pub use expert::MotionExpert;

use crate::observe::{ObservationConfig, PolicyInput};
use crate::task::{JointVec, NUM_JOINTS, TaskBuild, WeightedReward};
use physhsi_learn::env::{
    EnvError, EnvSpec, EpisodeSummary, ObsSchema, Observations, ReferenceActions, RewardTerm, StepOut,
    TerminalObs, VecEnv,
};
use physhsi_learn::linalg::Matrix;
use physhsi_sim::{DomainRandomization, G1Model, SimConfig, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use slot::{Shared, Slot, SlotOutput};
use std::collections::BTreeMap;
use std::sync::Arc;

/// How the episodes that ended in one step ended.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeEnd {
    /// Env index.
    pub env: usize,
    /// `time_out`, `blow_up` or the task's termination reason.
    pub reason: &'static str,
    /// Length in control steps.
    pub steps: u32,
    /// The task's info values of the final state.
    pub info: Vec<f32>,
    /// The task's success test on the final state (`None`: the task has none; a blow-up's
    /// garbage state is never tested).
    pub success: Option<bool>,
    /// The episode started from a reference state.
    pub reference_start: bool,
}

/// The end reason of an episode that ran to its time limit.
pub const TIME_OUT: &str = "time_out";
/// The end reason of an episode whose physics blew up (reset, never a termination).
pub const BLOW_UP: &str = "blow_up";

impl EpisodeEnd {
    /// Whether the task's termination test ended the episode (a fall, a lost track), not the
    /// time limit or a blow-up.
    pub fn terminated(&self) -> bool {
        self.reason != TIME_OUT && self.reason != BLOW_UP
    }
}

/// A batch of task environments.
pub struct TaskVecEnv {
    slots: Vec<Slot>,
    shared: Shared,
    spec: EnvSpec,
    pool: rayon::ThreadPool,
    make_task: Box<crate::task::EnvFactory>,
    model: Arc<G1Model>,
    /// The task's PD target pose of a zero action ([`TaskBuild::default_pose`]).
    default_pose: JointVec,
    sim_cfg: SimConfig,
    last_ends: Vec<EpisodeEnd>,
    blowups: u64,
    recording: Option<Recording>,
    /// Summed slot seconds in physics and in the rest of the step since the last
    /// [`VecEnv::take_physics_share`].
    step_seconds: (f64, f64),
    /// The upright assist's strength in tenths (rounded up) when it was last logged.
    assist_tenth_logged: Option<u8>,
}

/// An MCAP recording of the first envs, one message set per control step (50 Hz).
struct Recording {
    recorder: physhsi_record::Recorder,
    audit_schema: physhsi_record::JsonSchema,
    envs: usize,
    steps_left: u64,
    step: u64,
}

fn env_error(e: impl std::fmt::Display) -> EnvError {
    EnvError::Other(e.to_string())
}

impl TaskVecEnv {
    /// Builds `cfg.num_envs` worlds with the task's scene, their policy inputs laid out by
    /// `observation`. `rewards` are all terms in column order (task and regularization).
    pub fn new(
        build: TaskBuild,
        rewards: Vec<WeightedReward>,
        model: Arc<G1Model>,
        sim_cfg: SimConfig,
        randomization: DomainRandomization,
        cfg: EnvConfig,
        observation: ObservationConfig,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(cfg.num_envs > 0, "env.num_envs must be at least 1 (got 0)");
        observation.validate()?;
        anyhow::ensure!(cfg.amp_window > 0, "env.amp_window must be at least 1 (got 0)");
        crate::config::check_non_negative([(
            "env.reference_max_pelvis_error",
            cfg.reference_max_pelvis_error,
        )])?;
        cfg.assist.validate(sim_cfg.dt)?;
        let task_schema = build.task_observation.schema();
        let dt = sim_cfg.dt * sim_cfg.decimation as f32;
        let max_steps = (build.episode_length_s / dt).ceil() as u32;
        let threads = if cfg.threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            cfg.threads
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        let default_pose = model.default_pose(build.default_pose);
        let actor_input = observation.actor_input(build.task_obs_in_history);
        let critic_input = observation.critic_input();
        let spec = make_spec(
            &build,
            &rewards,
            &cfg,
            (&actor_input, &critic_input),
            &task_schema,
            dt,
            action_bounds(&model, &sim_cfg, &default_pose),
        );
        let reader = rewards.iter().find(|w| w.term.reads_reference());
        if build.motion.is_none() {
            if let Some(w) = reader {
                anyhow::bail!(
                    "reward term `{}` tracks reference clips, but the task declares no reference motions",
                    w.term.name()
                );
            }
            anyhow::ensure!(
                cfg.reference_max_pelvis_error == 0.0,
                "env.reference_max_pelvis_error = {}: ends episodes that stray from their reference clip, but the task declares no reference motions (expected 0)",
                cfg.reference_max_pelvis_error
            );
        }
        let tracks_reference = reader.is_some() || cfg.reference_max_pelvis_error > 0.0;
        let shared = Shared {
            cfg,
            randomization,
            rewards,
            task_observation: build.task_observation,
            actor_input,
            critic_input,
            reset_history: observation.reset_history,
            amp_layout: build.amp_layout,
            max_steps,
            task_info_dim: build.info_names.len(),
            reference: build.motion.clone(),
            tracks_reference,
            offers_reference_actions: false,
            harness: [0.0; 4],
            dt,
        };
        Ok(Self {
            slots: Vec::new(),
            shared,
            spec,
            pool,
            make_task: build.make_env,
            model,
            default_pose,
            sim_cfg,
            last_ends: Vec::new(),
            blowups: 0,
            recording: None,
            step_seconds: (0.0, 0.0),
            assist_tenth_logged: None,
        })
    }

    /// From now on every observation comes with the reference actions of the envs whose
    /// episode re-enacts a clip ([`Observations::reference_actions`], for behaviour cloning);
    /// an error when the task has no reference motions.
    pub fn offer_reference_actions(&mut self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.shared.reference.is_some(),
            "reference actions were asked for (learn.reference_actions.weight > 0), but the task declares no reference motions"
        );
        self.shared.offers_reference_actions = true;
        Ok(())
    }

    /// Records the first `envs` environments for the next `steps` control steps into `recorder`:
    /// their scene (frame transforms, collision shapes, objects) and the step audit
    /// ([`audit::StepAudit`]).
    pub fn start_recording(
        &mut self,
        recorder: physhsi_record::Recorder,
        envs: usize,
        steps: u64,
    ) -> anyhow::Result<()> {
        let audit_schema = audit::schema()?;
        self.recording = Some(Recording { recorder, audit_schema, envs, steps_left: steps, step: 0 });
        Ok(())
    }

    /// Finishes the recording (if any) and returns where it was written.
    pub fn finish_recording(&mut self) -> anyhow::Result<Option<physhsi_record::FinishedRecording>> {
        match self.recording.take() {
            Some(r) => Ok(Some(r.recorder.finish()?)),
            None => Ok(None),
        }
    }

    /// Writes the recorded envs' scene and their step audits (`audits`: env index, the snapshot
    /// the rewards were computed on, the unweighted terms, the end reason).
    fn record_step(
        &mut self,
        audits: Vec<(usize, crate::task::Snapshot, Vec<f32>, Option<&str>)>,
    ) -> Result<(), EnvError> {
        let Some(r) = self.recording.as_mut() else { return Ok(()) };
        if r.steps_left == 0 {
            return Ok(());
        }
        let time = physhsi_record::StepClock::POLICY_50HZ.at(r.step);
        for (i, slot) in self.slots.iter().take(r.envs).enumerate() {
            crate::scene_record::log_world(&mut r.recorder, time, i, &slot.world).map_err(env_error)?;
        }
        for (env, snapshot, values, reason) in audits {
            let terms = self
                .shared
                .rewards
                .iter()
                .zip(values)
                .map(|(w, value)| audit::AuditTerm {
                    name: w.term.name().to_string(),
                    group: audit::group_name(w.term.group()).to_string(),
                    value,
                    weight: w.weight,
                })
                .collect();
            let message = audit::StepAudit {
                env,
                recording_step: r.step,
                snapshot,
                terms,
                end_reason: reason.map(str::to_string),
            };
            r.recorder
                .log_json(physhsi_record::topics::AUDIT, time, &r.audit_schema, &message)
                .map_err(env_error)?;
        }
        r.step += 1;
        r.steps_left -= 1;
        Ok(())
    }

    /// How the episodes of the last step ended.
    pub fn last_episode_ends(&self) -> &[EpisodeEnd] {
        &self.last_ends
    }

    /// Blow-ups counted since the envs were created.
    pub fn blowups(&self) -> u64 {
        self.blowups
    }

    /// The worlds, for recording and inspection.
    pub fn worlds(&self) -> impl Iterator<Item = &World> {
        self.slots.iter().map(|s| &s.world)
    }

    /// The world of env `i`, mutably: for tools and tests that inject a state between steps
    /// (the next [`VecEnv::step`] takes it from there).
    pub fn world_mut(&mut self, i: usize) -> Option<&mut World> {
        self.slots.get_mut(i).map(|s| &mut s.world)
    }

    /// The snapshot of env `i`.
    pub fn snapshot(&self, i: usize) -> Option<crate::task::Snapshot> {
        self.slots.get(i).map(Slot::snapshot)
    }

    fn build_slots(&mut self, seed: u64) -> anyhow::Result<()> {
        let n = self.shared.cfg.num_envs;
        let make = &self.make_task;
        let model = &self.model;
        let sim_cfg = &self.sim_cfg;
        let default_pose = &self.default_pose;
        let shared = &self.shared;
        self.slots = self.pool.install(|| {
            (0..n)
                .into_par_iter()
                .map(|i| -> anyhow::Result<Slot> {
                    let mut world = World::new(model.clone(), sim_cfg)?;
                    world.set_default_pose(default_pose);
                    let mut task = make(i)?;
                    task.build_scene(&mut world)?;
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(i as u64);
                    Ok(Slot::new(world, task, rng, shared))
                })
                .collect::<anyhow::Result<Vec<Slot>>>()
        })?;
        Ok(())
    }
}

/// The action range that reaches every joint target within the URDF limits:
/// `(limit − q_default) / action_scale` per joint (`q0`: the task's default pose).
fn action_bounds(model: &G1Model, sim: &SimConfig, q0: &JointVec) -> Vec<[f32; 2]> {
    let (lo, hi) = (model.lower_limits(), model.upper_limits());
    (0..NUM_JOINTS)
        .map(|j| [(lo[j] - q0[j]) / sim.action_scale, (hi[j] - q0[j]) / sim.action_scale])
        .collect()
}

fn make_spec(
    build: &TaskBuild,
    rewards: &[WeightedReward],
    cfg: &EnvConfig,
    inputs: (&PolicyInput, &PolicyInput),
    task: &ObsSchema,
    dt: f32,
    action_bounds: Vec<[f32; 2]>,
) -> EnvSpec {
    let amp_obs = build.amp_layout.as_ref().map(|layout| {
        let mut slices = Vec::new();
        for k in 0..cfg.amp_window {
            for (name, len) in layout.schema() {
                slices.push((format!("frame[{k}].{name}"), len));
            }
        }
        ObsSchema::new(slices)
    });
    let mut info_names = build.info_names.clone();
    info_names.push(BLOW_UP.to_string());
    EnvSpec {
        actor_obs: inputs.0.schema(task),
        critic_obs: inputs.1.schema(task),
        action_dim: NUM_JOINTS,
        amp_obs,
        reward_terms: rewards
            .iter()
            .map(|w| RewardTerm { name: w.term.name().to_string(), group: w.term.group() })
            .collect(),
        info_names,
        dt,
        action_bounds: Some(action_bounds),
    }
}

impl VecEnv for TaskVecEnv {
    fn spec(&self) -> EnvSpec {
        self.spec.clone()
    }

    fn num_envs(&self) -> usize {
        self.shared.cfg.num_envs
    }

    fn reset(&mut self, seed: u64) -> Result<Observations, EnvError> {
        self.build_slots(seed).map_err(env_error)?;
        let shared = &self.shared;
        let obs: Vec<(Vec<f32>, Vec<f32>)> = self
            .pool
            .install(|| {
                self.slots.par_iter_mut().map(|s| s.reset(shared)).collect::<anyhow::Result<Vec<_>>>()
            })
            .map_err(env_error)?;
        let (actor, critic): (Vec<_>, Vec<_>) = obs.into_iter().unzip();
        let labels: Vec<Option<JointVec>> = self.slots.iter().map(|s| s.reference_action(shared)).collect();
        Ok(Observations {
            actor: rows(&actor, self.spec.actor_obs.dim()),
            critic: rows(&critic, self.spec.critic_obs.dim()),
            reference_actions: self.reference_actions(labels),
        })
    }

    fn step(&mut self, actions: &Matrix) -> Result<StepOut, EnvError> {
        if actions.rows != self.slots.len() || actions.cols != NUM_JOINTS {
            return Err(EnvError::Other(format!(
                "actions are {}×{}, expected {}×{NUM_JOINTS} (call reset first)",
                actions.rows,
                actions.cols,
                self.slots.len()
            )));
        }
        let shared = &self.shared;
        let audited = self.recording.as_ref().filter(|r| r.steps_left > 0).map_or(0, |r| r.envs);
        let mut outs: Vec<SlotOutput> = self
            .pool
            .install(|| {
                self.slots
                    .par_iter_mut()
                    .enumerate()
                    .map(|(i, slot)| {
                        let mut a = [0.0; NUM_JOINTS];
                        a.copy_from_slice(actions.row(i));
                        slot.step(&a, shared, i < audited)
                    })
                    .collect::<anyhow::Result<Vec<_>>>()
            })
            .map_err(env_error)?;
        let audits = outs
            .iter_mut()
            .enumerate()
            .filter_map(|(i, o)| o.audit.take().map(|s| (i, s, o.rewards.clone(), o.reason)))
            .collect();
        let out = self.assemble(outs);
        self.record_step(audits)?;
        Ok(out)
    }

    fn save_state(&self) -> Result<Vec<u8>, EnvError> {
        Err(EnvError::StateUnsupported(
            "rapier worlds (contact caches, solver warm starts) are not serialized; a resumed run restarts its environments from the run seed".into(),
        ))
    }

    fn load_state(&mut self, _bytes: &[u8]) -> Result<(), EnvError> {
        Err(EnvError::StateUnsupported("simulated task environments cannot restore a saved state".into()))
    }

    /// Sets the upright assist on every world and the harness's gains for the next steps from
    /// the training's env-step count ([`AssistConfig::strength`]); worlds keep the upright
    /// assist across episode resets and rebuilds, and the slots aim the harness every step.
    fn set_training_progress(&mut self, env_steps: u64) {
        let assist = &self.shared.cfg.assist;
        if !assist.enabled() {
            return;
        }
        let strength = assist.strength(env_steps);
        let tenth = (10.0 * strength).ceil() as u8;
        if self.assist_tenth_logged != Some(tenth) {
            tracing::info!(env_steps, strength = format!("{strength:.2}"), "training assist");
            self.assist_tenth_logged = Some(tenth);
        }
        let gains = assist.gains().scaled(strength);
        self.shared.harness = assist.harness.map(|g| g * strength);
        for slot in &mut self.slots {
            slot.world.set_upright_assist(gains);
        }
    }

    fn take_physics_share(&mut self) -> Option<f64> {
        let (physics, other) = std::mem::take(&mut self.step_seconds);
        (physics + other > 0.0).then(|| physics / (physics + other))
    }
}

impl TaskVecEnv {
    /// The envs' reference actions as the learner takes them; `None` unless
    /// [`TaskVecEnv::offer_reference_actions`] was called.
    fn reference_actions(&self, labels: Vec<Option<JointVec>>) -> Option<ReferenceActions> {
        if !self.shared.offers_reference_actions {
            return None;
        }
        let mut actions = Matrix::zeros(labels.len(), NUM_JOINTS);
        let present = labels.iter().map(Option::is_some).collect();
        for (i, a) in labels.iter().enumerate() {
            if let Some(a) = a {
                actions.row_mut(i).copy_from_slice(a);
            }
        }
        Some(ReferenceActions { actions, present })
    }

    fn assemble(&mut self, outs: Vec<SlotOutput>) -> StepOut {
        let n = outs.len();
        let terms = self.shared.rewards.len();
        let info_dim = self.spec.info_names.len();
        let mut rewards = Matrix::zeros(n, terms);
        let mut info = Matrix::zeros(n, info_dim);
        let mut amp = self.spec.amp_obs.as_ref().map(|s| Matrix::zeros(n, s.dim()));
        let mut amp_valid = Vec::with_capacity(if amp.is_some() { n } else { 0 });
        let mut dones = Vec::with_capacity(n);
        let mut timeouts = Vec::with_capacity(n);
        let mut terminal_obs = Vec::new();
        let mut episodes = Vec::new();
        let mut actor = Vec::with_capacity(n);
        let mut critic = Vec::with_capacity(n);
        let mut labels = Vec::with_capacity(n);
        self.last_ends.clear();
        for (i, o) in outs.into_iter().enumerate() {
            rewards.row_mut(i).copy_from_slice(&o.rewards);
            info.row_mut(i).copy_from_slice(&o.info);
            if let Some(m) = amp.as_mut() {
                m.row_mut(i).copy_from_slice(&o.amp);
                amp_valid.push(o.amp_valid);
            }
            dones.push(o.done);
            timeouts.push(o.timeout);
            self.step_seconds.0 += o.physics_s;
            self.step_seconds.1 += o.other_s;
            if o.reason == Some(BLOW_UP) {
                self.blowups += 1;
            }
            if let Some(reason) = o.reason {
                self.last_ends.push(EpisodeEnd {
                    env: i,
                    reason,
                    steps: o.episode_steps,
                    info: o.info.clone(),
                    success: o.success,
                    reference_start: o.reference_start,
                });
                episodes.push(EpisodeSummary {
                    env: i,
                    steps: o.episode_steps,
                    success: o.success,
                    reference_start: o.reference_start,
                    reason: reason.to_string(),
                });
            }
            if let (Some(a), Some(c)) = (o.terminal_actor, o.terminal_critic) {
                terminal_obs.push(TerminalObs { env: i, actor: a, critic: c });
            }
            actor.push(o.actor);
            critic.push(o.critic);
            labels.push(o.reference_action);
        }
        StepOut {
            obs: Observations {
                actor: rows(&actor, self.spec.actor_obs.dim()),
                critic: rows(&critic, self.spec.critic_obs.dim()),
                reference_actions: self.reference_actions(labels),
            },
            rewards,
            dones,
            timeouts,
            terminal_obs,
            amp,
            amp_valid,
            episodes,
            info,
        }
    }

    /// Every reward term's unweighted value for `s`, in column order: what the env computes
    /// each step and what the audit log records, so a logged snapshot can be re-scored.
    pub fn reward_values(&self, s: &crate::task::Snapshot) -> Vec<f32> {
        self.shared.rewards.iter().map(|w| w.term.compute(s)).collect()
    }

    /// Term weights by name, as the learner's config expects them.
    pub fn reward_weights(&self) -> BTreeMap<String, f32> {
        self.shared.rewards.iter().map(|w| (w.term.name().to_string(), w.weight)).collect()
    }
}

fn rows(vs: &[Vec<f32>], dim: usize) -> Matrix {
    let mut m = Matrix::zeros(vs.len(), dim);
    for (i, v) in vs.iter().enumerate() {
        m.row_mut(i).copy_from_slice(v);
    }
    m
}

const _: () = assert!(crate::observe::PROPRIO_DIM == 108);
