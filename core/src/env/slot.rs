//! One environment: a simulated world, the task's per-env state, its random stream, the step
//! memory and the observation and discriminator histories.

use super::amp::frame_features;
use super::capture::{StepMemory, capture, remember};
use super::config::EnvConfig;
use crate::observe::{InputSources, ObjectSource, ObsHistory, PolicyInput};
use crate::task::{
    EstimateState, JointVec, NUM_JOINTS, ObjectEstimate, ReferencePelvis, ReferenceTarget, Snapshot, TaskEnv,
    WeightedReward, estimate_in_base,
};
use physhsi_math::{Vec3, heading, heading_quat};
use physhsi_motion::features::AmpLayout;
use physhsi_motion::library::{MotionLib, MotionState};
use physhsi_sim::{DomainRandomization, PelvisHarness, World};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// What every slot shares (read-only while stepping).
pub struct Shared {
    /// Environment settings.
    pub cfg: EnvConfig,
    /// Domain randomization, sampled per episode.
    pub randomization: DomainRandomization,
    /// Every reward term (task and regularization) in column order.
    pub rewards: Vec<WeightedReward>,
    /// The task's observation.
    pub task_observation: Box<dyn crate::task::Observation>,
    /// The actor's input: its terms, names and history.
    pub actor_input: PolicyInput,
    /// The critic's input.
    pub critic_input: PolicyInput,
    /// An episode start refills the actor's history with its first frame
    /// ([`crate::observe::ObservationConfig::reset_history`]).
    pub reset_history: bool,
    /// Discriminator feature layout.
    pub amp_layout: Option<AmpLayout>,
    /// Time-out in control steps.
    pub max_steps: u32,
    /// Number of info values the task writes.
    pub task_info_dim: usize,
    /// The motion library episodes track ([`TaskEnv::tracked_clip`]); `None` when the task has
    /// no reference motions.
    pub reference: Option<Arc<MotionLib>>,
    /// Something reads [`Snapshot::reference`]: a reward term, or
    /// [`EnvConfig::reference_max_pelvis_error`]; without a reader it is not computed.
    pub tracks_reference: bool,
    /// The learner asked for reference actions ([`Slot::reference_action`]).
    pub offers_reference_actions: bool,
    /// The pelvis harness's gains now ([`super::AssistConfig::harness`] at the schedule's
    /// strength); all 0 = none.
    pub harness: [f32; 4],
    /// Control step (s).
    pub dt: f32,
}

/// The episode's start pelvis and the clip's, and the heading turn from the clip's to it.
#[derive(Debug, Clone, Copy)]
struct HarnessOrigin {
    pelvis: Vec3,
    clip_pelvis: Vec3,
    turn: physhsi_math::Quat,
    /// The episode's share of the harness strength ([`super::HarnessShare`]).
    share: f32,
}

/// What one slot produced in one step.
#[derive(Debug, Clone, Default)]
pub struct SlotOutput {
    /// The discriminator window shows this episode's own motion (see
    /// [`physhsi_learn::env::StepOut::amp_valid`]).
    pub amp_valid: bool,
    /// Actor observation of the final state, for ended envs (the last valid one after a
    /// blow-up).
    pub terminal_actor: Option<Vec<f32>>,
    /// The task's success test on the final state, for ended envs.
    pub success: Option<bool>,
    /// The ended episode started from a reference state.
    pub reference_start: bool,
    /// Seconds this step spent in the world's physics substeps.
    pub physics_s: f64,
    /// Seconds it spent on everything else (snapshot, observations, rewards, reset).
    pub other_s: f64,
    /// Actor observation after the step (after the reset for ended envs).
    pub actor: Vec<f32>,
    /// Critic observation, likewise.
    pub critic: Vec<f32>,
    /// The reference action for that observation ([`Slot::reference_action`]).
    pub reference_action: Option<JointVec>,
    /// Unweighted reward terms.
    pub rewards: Vec<f32>,
    /// Episode ended.
    pub done: bool,
    /// Truncated (time limit or blow-up) rather than terminated.
    pub timeout: bool,
    /// Why it ended (`time_out`, a task termination, `blow_up`).
    pub reason: Option<&'static str>,
    /// Critic observation of the final state, for ended envs.
    pub terminal_critic: Option<Vec<f32>>,
    /// Discriminator window ending with the reached state.
    pub amp: Vec<f32>,
    /// Task info values followed by the blow-up flag.
    pub info: Vec<f32>,
    /// Reward values that were not finite (replaced by 0).
    pub nonfinite_rewards: u32,
    /// Episode length in steps, for ended envs.
    pub episode_steps: u32,
    /// The snapshot the rewards were computed on, for audited envs (not for blow-ups).
    pub audit: Option<Snapshot>,
}

/// One environment.
pub struct Slot {
    /// The simulated world.
    pub world: World,
    /// The task's per-env state.
    pub task: Box<dyn TaskEnv>,
    /// This env's random stream.
    pub rng: ChaCha8Rng,
    memory: StepMemory,
    step: u32,
    history: ObsHistory,
    amp: Option<ObsHistory>,
    /// Discriminator frames pushed since the episode began.
    amp_frames: usize,
    /// The observations returned by the last step (a blow-up's terminal observation).
    last_obs: (Vec<f32>, Vec<f32>),
    /// The clip the episode re-enacts and its start time ([`TaskEnv::tracked_clip`]).
    tracked: Option<(usize, f32)>,
    /// Where the harness carries the clip's path to ([`Slot::harness_origin_at`]).
    harness_origin: Option<HarnessOrigin>,
}

impl Slot {
    /// A slot around a world whose scene the task has built.
    pub fn new(world: World, task: Box<dyn TaskEnv>, rng: ChaCha8Rng, shared: &Shared) -> Self {
        let frame = shared.actor_input.frame_width(&shared.task_observation.schema());
        let memory = StepMemory::at_reset(&world);
        let amp = shared.amp_layout.as_ref().map(|l| ObsHistory::new(shared.cfg.amp_window, l.dim()));
        Self {
            world,
            task,
            rng,
            memory,
            step: 0,
            history: ObsHistory::new(shared.actor_input.history_length(), frame),
            amp,
            amp_frames: 0,
            last_obs: (Vec::new(), Vec::new()),
            tracked: None,
            harness_origin: None,
        }
    }

    /// The snapshot of the current state.
    pub fn snapshot(&self) -> Snapshot {
        let mut s = capture(&self.world, &self.memory, self.step);
        s.task_state = self.task.task_state();
        s
    }

    /// Starts a new episode and returns its first (actor, critic) observation.
    ///
    /// The discriminator window keeps the previous episode's frames, as the release does (spec
    /// §1.5): refilling it with the reset frame would show a frozen pose with non-zero velocity
    /// that no reference window has (issue 7, F3). Until `amp_window` frames of the new
    /// episode are in it, the window is reported invalid.
    pub fn reset(&mut self, shared: &Shared) -> anyhow::Result<(Vec<f32>, Vec<f32>)> {
        self.task.reset(&mut self.world, &mut self.rng)?;
        let params = shared.randomization.sample(self.world.model(), &mut self.rng);
        self.world.set_episode_params(&params)?;
        self.world.reset_delay_buffer();
        for (_, mask) in self.task.observed_objects() {
            mask.reset(&mut self.rng);
        }
        self.memory = StepMemory::at_reset(&self.world);
        self.step = 0;
        self.tracked = self.task.tracked_clip();
        let s = self.snapshot();
        let (frame, current) = self.actor_frame(&s, shared);
        if shared.reset_history {
            self.history.reset(&frame);
        } else {
            self.history.push(&frame);
        }
        if let (Some(window), Some(layout)) = (self.amp.as_mut(), shared.amp_layout.as_ref()) {
            let mut f = vec![0.0; layout.dim()];
            frame_features(layout, &s, self.task.amp_object(&s), self.task.amp_marker(&s), &mut f)
                .map_err(anyhow::Error::msg)?;
            window.push(&f);
        }
        self.amp_frames = 1;
        self.harness_origin = self.harness_origin_at(&s, shared);
        self.aim_harness(shared);
        let obs = (shared.actor_input.assemble(&self.history, &current), self.critic_obs(&s, shared));
        self.last_obs = obs.clone();
        Ok(obs)
    }

    /// The newest actor history frame ([`PolicyInput::write_stacked`]) and the actor's values
    /// written once after the history ([`PolicyInput::write_current`]).
    fn actor_frame(&mut self, s: &Snapshot, shared: &Shared) -> (Vec<f32>, Vec<f32>) {
        let mut objects = Perceived { task: self.task.as_mut(), estimates: &[] };
        let mut src = InputSources {
            snapshot: s,
            stale_feet: Some(self.memory.prev_feet),
            objects: &mut objects,
            noise: &mut self.rng,
        };
        let (mut frame, mut current) = (Vec::new(), Vec::new());
        shared.actor_input.write_stacked(&mut src, shared.task_observation.as_ref(), &mut frame);
        shared.actor_input.write_current(&mut src, shared.task_observation.as_ref(), &mut current);
        (frame, current)
    }

    /// The critic's privileged input ([`PolicyInput::critic`]).
    pub fn critic_obs(&mut self, s: &Snapshot, shared: &Shared) -> Vec<f32> {
        let mut objects = TruePoses(self.task.as_mut());
        let mut src = InputSources {
            snapshot: s,
            stale_feet: Some(self.memory.prev_feet),
            objects: &mut objects,
            noise: &mut self.rng,
        };
        let mut out = Vec::new();
        shared.critic_input.write_current(&mut src, shared.task_observation.as_ref(), &mut out);
        out
    }

    /// One control step with `action`; resets the env when the episode ends. With `audit`, the
    /// output keeps the snapshot the rewards were computed on.
    ///
    /// A blow-up (a world reporting NaN or absurd states) truncates the episode: no reward, an
    /// invalid discriminator window, the last valid observations as the terminal ones, and a
    /// reset — the garbage state is neither a failure the policy is blamed for nor a free exit.
    pub fn step(&mut self, action: &JointVec, shared: &Shared, audit: bool) -> anyhow::Result<SlotOutput> {
        let n_terms = shared.rewards.len();
        let mut out = SlotOutput {
            rewards: vec![0.0; n_terms],
            info: vec![0.0; shared.task_info_dim + 1],
            ..SlotOutput::default()
        };
        self.memory.push_action(action);
        let t_physics = std::time::Instant::now();
        let health = self.world.step(action);
        out.physics_s = t_physics.elapsed().as_secs_f64();
        let t_other = std::time::Instant::now();
        let mut s = self.snapshot();
        let blown = !health.is_ok() || !snapshot_is_finite(&s);
        if blown {
            out.done = true;
            out.timeout = true;
            out.reason = Some(super::BLOW_UP);
            out.info[shared.task_info_dim] = 1.0;
            if let Some(window) = self.amp.as_ref() {
                window.extend_flat(&mut out.amp);
            }
            out.episode_steps = self.step + 1;
            out.reference_start = self.task.started_from_reference();
            let (actor, critic) = std::mem::take(&mut self.last_obs);
            out.terminal_actor = Some(actor);
            out.terminal_critic = Some(critic);
            self.world.reset_to_default();
            let (actor, critic) = self.reset(shared)?;
            out.actor = actor;
            out.critic = critic;
            out.reference_action = self.reference_action(shared);
            out.other_s = t_other.elapsed().as_secs_f64();
            return Ok(out);
        }
        self.step += 1;
        self.task.advance(&s);
        s.stage = self.task.stage();
        s.task_state = self.task.task_state();
        s.reference = self.reference_target(&s, shared);
        self.aim_harness(shared);
        for (k, w) in shared.rewards.iter().enumerate() {
            let v = w.term.compute(&s);
            if v.is_finite() {
                out.rewards[k] = v;
            } else {
                out.nonfinite_rewards += 1;
            }
        }
        if let (Some(window), Some(layout)) = (self.amp.as_mut(), shared.amp_layout.as_ref()) {
            let mut f = vec![0.0; layout.dim()];
            frame_features(layout, &s, self.task.amp_object(&s), self.task.amp_marker(&s), &mut f)
                .map_err(anyhow::Error::msg)?;
            window.push(&f);
            window.extend_flat(&mut out.amp);
            self.amp_frames += 1;
            out.amp_valid = self.amp_frames >= shared.cfg.amp_window;
        }
        self.task.info(&s, &mut out.info[..shared.task_info_dim]);
        if audit {
            out.audit = Some(s.clone());
        }
        let termination = self.task.termination(&s).or_else(|| tracking_lost(&s, &shared.cfg));
        let timeout = self.step >= shared.max_steps;
        let (frame, current) = self.actor_frame(&s, shared);
        self.history.push(&frame);
        // The critic sees the same (possibly stale) feet as the actor: build it before the
        // step memory moves on (issue 7, F8).
        let critic = self.critic_obs(&s, shared);
        let actor = shared.actor_input.assemble(&self.history, &current);
        remember(&mut self.memory, &self.world, &s);
        if termination.is_some() || timeout {
            out.done = true;
            out.timeout = termination.is_none();
            out.reason = Some(termination.unwrap_or(super::TIME_OUT));
            out.success = self.task.success(&s);
            out.reference_start = self.task.started_from_reference();
            out.terminal_actor = Some(actor);
            out.terminal_critic = Some(critic);
            out.episode_steps = self.step;
            let (actor, critic) = self.reset(shared)?;
            out.actor = actor;
            out.critic = critic;
        } else {
            self.last_obs = (actor.clone(), critic.clone());
            out.actor = actor;
            out.critic = critic;
        }
        out.reference_action = self.reference_action(shared);
        out.other_s = t_other.elapsed().as_secs_f64();
        Ok(out)
    }

    /// Where the tracked clip is as many control steps after the episode's start as the episode
    /// has run (its last frame once it has ended), its pelvis placed relative to the task's
    /// object ([`TaskEnv::amp_object`]) as the clip has it relative to its own; `None` when
    /// nothing reads it or the episode follows no clip.
    fn reference_target(&self, s: &Snapshot, shared: &Shared) -> Option<ReferenceTarget> {
        if !shared.tracks_reference {
            return None;
        }
        let (at, q) = self.tracked_state(shared, 0)?;
        let pelvis = match (at.object, self.task.amp_object(s)) {
            (Some(clip_object), Some(object)) => {
                let offset =
                    heading_quat(&clip_object.rot).inverse_transform_vector(&(at.root_pos - clip_object.pos));
                Some(ReferencePelvis {
                    pos: object.pos + heading_quat(&object.rot).transform_vector(&offset),
                    heading: heading(&object.rot) + heading(&at.root_rot) - heading(&clip_object.rot),
                })
            }
            _ => None,
        };
        Some(ReferenceTarget { q, pelvis })
    }

    /// Where an episode starting in `s` carries the tracked clip's path to (its start pelvis,
    /// the clip's, and the heading turn between them) and the episode's share of the harness
    /// (drawn from this env's stream, [`super::HarnessShare::draw`]); `None` without a harness
    /// in the config or a clip to follow.
    fn harness_origin_at(&mut self, s: &Snapshot, shared: &Shared) -> Option<HarnessOrigin> {
        if shared.cfg.assist.harness.iter().all(|g| *g == 0.0) {
            return None;
        }
        let (clip, _) = self.tracked_state(shared, 0)?;
        Some(HarnessOrigin {
            pelvis: s.base.pos,
            clip_pelvis: clip.root_pos,
            turn: heading_quat(&s.base.rot) * heading_quat(&clip.root_rot).inverse(),
            share: shared.cfg.assist.harness_per_episode.draw(&mut self.rng),
        })
    }

    /// Points the world's pelvis harness at the tracked clip's pelvis one control step ahead
    /// (the end of the next step), the clip's path carried over to where this episode
    /// started ([`Slot::harness_origin_at`]: its horizontal displacement and heading change from
    /// the clip's start frame applied to the episode's start pelvis; heights and tilts as in the
    /// clip), with the harness's current gains times the episode's share; none when they are 0
    /// or the episode follows no clip.
    fn aim_harness(&mut self, shared: &Shared) {
        if shared.harness.iter().all(|g| *g == 0.0) {
            self.world.set_pelvis_harness(None);
            return;
        }
        let harness = self.harness_origin.as_ref().zip(self.tracked_state(shared, 1)).map(|(o, (at, _))| {
            let shift = o.turn * (at.root_pos - o.clip_pelvis);
            let [stiffness, damping, angular_stiffness, angular_damping] =
                shared.harness.map(|g| g * o.share);
            PelvisHarness {
                pos: Vec3::new(o.pelvis.x + shift.x, o.pelvis.y + shift.y, at.root_pos.z),
                rot: o.turn * at.root_rot,
                lin_vel: o.turn * at.lin_vel,
                ang_vel: o.turn * at.ang_vel,
                stiffness,
                damping,
                angular_stiffness,
                angular_damping,
            }
        });
        self.world.set_pelvis_harness(harness);
    }

    /// The action whose PD targets are the tracked clip's joints one control step after the
    /// current state (its last frame once the clip has ended): what replaying the clip would
    /// command from here. `None` when the learner did not ask for them or the episode follows
    /// no clip.
    pub fn reference_action(&self, shared: &Shared) -> Option<JointVec> {
        if !shared.offers_reference_actions {
            return None;
        }
        let (_, q) = self.tracked_state(shared, 1)?;
        Some(self.world.action_for_targets(&q))
    }

    /// The tracked clip's state and joints `steps_ahead` control steps after the episode's
    /// current step (clamped to the clip's end).
    fn tracked_state(&self, shared: &Shared, steps_ahead: u32) -> Option<(MotionState, JointVec)> {
        let (lib, (clip, start)) = (shared.reference.as_ref()?, self.tracked?);
        let time = (start + (self.step + steps_ahead) as f32 * shared.dt).min(lib.duration(clip));
        let at = lib.state(clip, time, true);
        let mut q = [0.0; NUM_JOINTS];
        for (dst, src) in q.iter_mut().zip(&at.joint_pos) {
            *dst = *src;
        }
        Some((at, q))
    }
}

/// The actor's objects: an object with a perception estimate (deployment: the localization
/// named its state) as it is, any other through the task's perception mask; an object missing
/// from the scene is reported masked.
pub(crate) struct Perceived<'a> {
    pub(crate) task: &'a mut dyn TaskEnv,
    /// Objects whose pose in the snapshot is already an estimate, with its state (none in
    /// training).
    pub(crate) estimates: &'a [(String, EstimateState)],
}

impl ObjectSource for Perceived<'_> {
    fn estimates(&mut self, s: &Snapshot, noise: &mut dyn rand::RngCore) -> Vec<ObjectEstimate> {
        let mut out = Vec::new();
        for (name, mask) in self.task.observed_objects() {
            let estimated = self.estimates.iter().find(|(n, _)| n == name).map(|(_, state)| *state);
            out.push(match (s.object(name), estimated) {
                (Some(o), Some(state)) => estimate_in_base(s, &o.pose, state, 0.0),
                (Some(o), None) => mask.perceive(s, &o.pose, noise),
                (None, _) => estimate_in_base(s, &s.links.torso, EstimateState::Masked, 0.0),
            });
        }
        out
    }
}

/// The critic's objects: the true poses.
struct TruePoses<'a>(&'a mut dyn TaskEnv);

impl ObjectSource for TruePoses<'_> {
    fn estimates(&mut self, s: &Snapshot, _: &mut dyn rand::RngCore) -> Vec<ObjectEstimate> {
        self.0
            .observed_objects()
            .into_iter()
            .map(|(name, _)| match s.object(name) {
                Some(o) => estimate_in_base(s, &o.pose, EstimateState::Fine, 0.0),
                None => estimate_in_base(s, &s.links.torso, EstimateState::Masked, 0.0),
            })
            .collect()
    }
}

/// Reason of an episode ended by [`EnvConfig::reference_max_pelvis_error`].
const TRACKING_LOST: &str = "tracking_lost";

/// `Some(TRACKING_LOST)` when the pelvis is farther from the tracked clip's than the config
/// allows.
fn tracking_lost(s: &Snapshot, cfg: &EnvConfig) -> Option<&'static str> {
    let limit = cfg.reference_max_pelvis_error;
    let pelvis = s.reference.as_ref()?.pelvis?;
    (limit > 0.0 && (s.base.pos - pelvis.pos).norm() > limit).then_some(TRACKING_LOST)
}

fn snapshot_is_finite(s: &Snapshot) -> bool {
    let vecs = [s.base.pos, s.base.lin_vel, s.base.ang_vel];
    vecs.iter().all(|v| v.iter().all(|x| x.is_finite()))
        && s.base.rot.coords.iter().all(|x| x.is_finite())
        && s.q.iter().chain(&s.qd).chain(&s.tau).all(|x| x.is_finite())
}
