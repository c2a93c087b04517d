//! Toy environments for the learning-proof tests: a 2-D point mass reaching random goals, and a
//! point mass whose reference motion runs around the unit circle. Both save and restore their
//! full state (per-env RNG positions included) for the bit-exact resume test.

#![allow(dead_code)] // each test binary uses a subset of these helpers

use physhsi_learn::config::{CriticKind, LearnConfig, Profile, StyleSchedule};
use physhsi_learn::{
    EnvError, EnvSpec, EpisodeSummary, ExpertSource, InferencePolicy, Matrix, ObsSchema, Observations,
    ReferenceActions, RewardGroup, RewardTerm, StepOut, TerminalObs, VecEnv,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Per-env random streams and their saved form (seed, word position).
#[derive(Clone)]
pub struct Streams(pub Vec<ChaCha8Rng>);

impl Streams {
    pub fn new(seed: u64, n: usize) -> Self {
        Self(
            (0..n)
                .map(|e| ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9).wrapping_add(e as u64)))
                .collect(),
        )
    }
    fn save(&self) -> Vec<(Vec<u8>, String)> {
        self.0.iter().map(|r| (r.get_seed().to_vec(), r.get_word_pos().to_string())).collect()
    }
    fn load(saved: &[(Vec<u8>, String)]) -> Result<Self, EnvError> {
        saved
            .iter()
            .map(|(seed, pos)| {
                let seed: [u8; 32] =
                    seed.clone().try_into().map_err(|_| EnvError::Other("bad seed".into()))?;
                let mut r = ChaCha8Rng::from_seed(seed);
                r.set_word_pos(pos.parse().map_err(|_| EnvError::Other("bad word pos".into()))?);
                Ok(r)
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Self)
    }
}

fn norm(v: [f32; 2]) -> f32 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

// ---------------------------------------------------------------------------------------------
// Point mass reaching random goals.

/// 2-D point mass, velocity control (|a| clipped to 1, step 0.1), goal and start uniform in
/// [−1, 1]², 25-step episodes ending by time-out. Task term `distance` = −‖g − p‖, regularization
/// `effort` = −‖a‖², info `success` = ‖g − p‖ < 0.1. Actor sees g − p (and, when symmetric, the
/// time left); the critic always sees g − p and the time left.
pub struct PointReach {
    pub n: usize,
    pub asymmetric: bool,
    pub horizon: usize,
    /// When set to `k`: even envs offer the reference action `k·(g − p)`, odd envs none.
    pub reference_gain: Option<f32>,
    pos: Vec<[f32; 2]>,
    goal: Vec<[f32; 2]>,
    t: Vec<usize>,
    streams: Streams,
}

/// A restored toy state: the two 2-vectors per env, the step counters, the streams.
type Loaded = (Vec<[f32; 2]>, Vec<[f32; 2]>, Vec<usize>, Streams);

/// Saved state of either toy: two per-env 2-vectors, step counters and the RNG streams.
#[derive(Serialize, Deserialize)]
struct ToyState {
    a: Vec<[f32; 2]>,
    b: Vec<[f32; 2]>,
    t: Vec<usize>,
    streams: Vec<(Vec<u8>, String)>,
}

impl ToyState {
    fn save(a: &[[f32; 2]], b: &[[f32; 2]], t: &[usize], streams: &Streams) -> Result<Vec<u8>, EnvError> {
        let s = ToyState { a: a.to_vec(), b: b.to_vec(), t: t.to_vec(), streams: streams.save() };
        serde_json::to_vec(&s).map_err(|e| EnvError::Other(e.to_string()))
    }
    fn load(bytes: &[u8]) -> Result<Loaded, EnvError> {
        let s: ToyState = serde_json::from_slice(bytes).map_err(|e| EnvError::Other(e.to_string()))?;
        Ok((s.a, s.b, s.t, Streams::load(&s.streams)?))
    }
}

impl PointReach {
    pub fn new(n: usize, asymmetric: bool) -> Self {
        Self {
            n,
            asymmetric,
            horizon: 25,
            reference_gain: None,
            pos: vec![[0.0; 2]; n],
            goal: vec![[0.0; 2]; n],
            t: vec![0; n],
            streams: Streams::new(0, n),
        }
    }
    fn respawn(&mut self, e: usize) {
        let r = &mut self.streams.0[e];
        self.pos[e] = [r.random_range(-1.0..1.0), r.random_range(-1.0..1.0)];
        self.goal[e] = [r.random_range(-1.0..1.0), r.random_range(-1.0..1.0)];
        self.t[e] = 0;
    }
    fn critic_row(&self, e: usize) -> Vec<f32> {
        let d = [self.goal[e][0] - self.pos[e][0], self.goal[e][1] - self.pos[e][1]];
        vec![d[0], d[1], 1.0 - self.t[e] as f32 / self.horizon as f32]
    }
    fn obs(&self) -> Observations {
        let ad = if self.asymmetric { 2 } else { 3 };
        let mut actor = Matrix::zeros(self.n, ad);
        let mut critic = Matrix::zeros(self.n, 3);
        for e in 0..self.n {
            let c = self.critic_row(e);
            actor.row_mut(e).copy_from_slice(&c[..ad]);
            critic.row_mut(e).copy_from_slice(&c);
        }
        let reference_actions = self.reference_gain.map(|k| {
            let mut actions = Matrix::zeros(self.n, 2);
            let present: Vec<bool> = (0..self.n).map(|e| e % 2 == 0).collect();
            for e in (0..self.n).filter(|e| present[*e]) {
                let c = self.critic_row(e);
                actions.row_mut(e).copy_from_slice(&[k * c[0], k * c[1]]);
            }
            ReferenceActions { actions, present }
        });
        Observations { actor, critic, reference_actions }
    }
}

/// Mean goal distance of `policy` after 24 deterministic steps in 256 fresh envs.
pub fn reach_distance(policy: &InferencePolicy, asymmetric: bool) -> f32 {
    let mut env = PointReach::new(256, asymmetric);
    let mut obs = env.reset(99).expect("reset");
    for _ in 0..24 {
        let a = policy.act(&obs.actor).expect("act");
        obs = env.step(&a).expect("step").obs;
    }
    let d = env.final_distance();
    d.iter().sum::<f32>() / d.len() as f32
}

impl PointReach {
    /// Current distance of every env to its goal.
    pub fn final_distance(&self) -> Vec<f32> {
        (0..self.n)
            .map(|e| norm([self.goal[e][0] - self.pos[e][0], self.goal[e][1] - self.pos[e][1]]))
            .collect()
    }
}

impl VecEnv for PointReach {
    fn spec(&self) -> EnvSpec {
        let actor = if self.asymmetric {
            ObsSchema::new([("goal_offset", 2)])
        } else {
            ObsSchema::new([("goal_offset", 2), ("time_left", 1)])
        };
        EnvSpec {
            actor_obs: actor,
            critic_obs: ObsSchema::new([("goal_offset", 2), ("time_left", 1)]),
            action_dim: 2,
            amp_obs: None,
            reward_terms: vec![
                RewardTerm { name: "distance".into(), group: RewardGroup::Task },
                RewardTerm { name: "effort".into(), group: RewardGroup::Regularization },
            ],
            info_names: vec!["success".into()],
            dt: 0.1,
            action_bounds: Some(vec![[-1.0, 1.0]; 2]),
        }
    }
    fn num_envs(&self) -> usize {
        self.n
    }
    fn reset(&mut self, seed: u64) -> Result<Observations, EnvError> {
        self.streams = Streams::new(seed, self.n);
        for e in 0..self.n {
            self.respawn(e);
        }
        Ok(self.obs())
    }
    fn step(&mut self, actions: &Matrix) -> Result<StepOut, EnvError> {
        let n = self.n;
        let mut rewards = Matrix::zeros(n, 2);
        let mut info = Matrix::zeros(n, 1);
        let (mut dones, mut timeouts, mut terminal) = (vec![false; n], vec![false; n], Vec::new());
        let mut episodes = Vec::new();
        for e in 0..n {
            let a = actions.row(e);
            let a = [a[0].clamp(-1.0, 1.0), a[1].clamp(-1.0, 1.0)];
            self.pos[e][0] += 0.1 * a[0];
            self.pos[e][1] += 0.1 * a[1];
            self.t[e] += 1;
            let dist = norm([self.goal[e][0] - self.pos[e][0], self.goal[e][1] - self.pos[e][1]]);
            rewards.row_mut(e).copy_from_slice(&[-dist, -(a[0] * a[0] + a[1] * a[1])]);
            info.row_mut(e)[0] = if dist < 0.1 { 1.0 } else { 0.0 };
            if self.t[e] >= self.horizon {
                dones[e] = true;
                timeouts[e] = true;
                let critic = self.critic_row(e);
                let ad = if self.asymmetric { 2 } else { 3 };
                terminal.push(TerminalObs { env: e, actor: critic[..ad].to_vec(), critic });
                episodes.push(EpisodeSummary {
                    env: e,
                    steps: self.horizon as u32,
                    success: Some(dist < 0.1),
                    reference_start: false,
                    reason: "time_out".into(),
                });
                self.respawn(e);
            }
        }
        Ok(StepOut {
            obs: self.obs(),
            rewards,
            dones,
            timeouts,
            terminal_obs: terminal,
            amp: None,
            amp_valid: Vec::new(),
            episodes,
            info,
        })
    }
    fn save_state(&self) -> Result<Vec<u8>, EnvError> {
        ToyState::save(&self.pos, &self.goal, &self.t, &self.streams)
    }
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), EnvError> {
        (self.pos, self.goal, self.t, self.streams) = ToyState::load(bytes)?;
        Ok(())
    }
}

/// Small-network PPO config for the reaching toy (paper profile otherwise).
pub fn reach_config(critic: CriticKind, seed: u64) -> LearnConfig {
    let mut c = LearnConfig::for_profile(Profile::Paper);
    c.seed = seed;
    c.steps_per_env = 25;
    c.networks.actor_hidden = vec![32, 32];
    c.networks.critic_hidden = vec![32, 32];
    c.networks.critic = critic;
    c.reward.weights = [("distance".to_string(), 1.0), ("effort".to_string(), 0.01)].into();
    // The toys' weights and return thresholds are per step, not per second.
    c.reward.dt_scaled_weights = false;
    c.reward.style = StyleSchedule::Constant { value: 0.0 };
    c
}

// ---------------------------------------------------------------------------------------------
// Point mass with a circle motion prior.

/// Angular speed of the reference motion (rad/s) on the unit circle, and the step (s).
pub const OMEGA: f32 = 1.0;
pub const DT: f32 = 0.1;

/// 2-D point mass, velocity control (each component clipped to ±2), start at radius
/// U(0.5, 1.5) and a uniform angle, 40-step episodes. Actor and critic see [p, v_prev]; the AMP
/// window is two frames [p, v] (t* = 1). Only reward term: regularization `effort` = −‖a‖².
pub struct Circle {
    pub n: usize,
    pub horizon: usize,
    pub pos: Vec<[f32; 2]>,
    pub vel: Vec<[f32; 2]>,
    t: Vec<usize>,
    streams: Streams,
}

impl Circle {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            horizon: 40,
            pos: vec![[0.0; 2]; n],
            vel: vec![[0.0; 2]; n],
            t: vec![0; n],
            streams: Streams::new(0, n),
        }
    }
    fn respawn(&mut self, e: usize) {
        let r = &mut self.streams.0[e];
        let (rad, ang) = (r.random_range(0.5f32..1.5), r.random_range(0.0f32..std::f32::consts::TAU));
        self.pos[e] = [rad * ang.cos(), rad * ang.sin()];
        self.vel[e] = [0.0, 0.0];
        self.t[e] = 0;
    }
    fn frame(&self, e: usize) -> [f32; 4] {
        [self.pos[e][0], self.pos[e][1], self.vel[e][0], self.vel[e][1]]
    }
    fn obs(&self) -> Observations {
        let mut m = Matrix::zeros(self.n, 4);
        for e in 0..self.n {
            m.row_mut(e).copy_from_slice(&self.frame(e));
        }
        Observations { actor: m.clone(), critic: m, reference_actions: None }
    }
}

impl VecEnv for Circle {
    fn spec(&self) -> EnvSpec {
        let frame = |k: usize| [(format!("frame{k}.pos"), 2), (format!("frame{k}.vel"), 2)];
        EnvSpec {
            actor_obs: ObsSchema::new([("pos", 2), ("vel", 2)]),
            critic_obs: ObsSchema::new([("pos", 2), ("vel", 2)]),
            action_dim: 2,
            amp_obs: Some(ObsSchema::new(frame(0).into_iter().chain(frame(1)))),
            reward_terms: vec![RewardTerm { name: "effort".into(), group: RewardGroup::Regularization }],
            info_names: vec![],
            dt: DT,
            action_bounds: Some(vec![[-2.0, 2.0]; 2]),
        }
    }
    fn num_envs(&self) -> usize {
        self.n
    }
    fn reset(&mut self, seed: u64) -> Result<Observations, EnvError> {
        self.streams = Streams::new(seed, self.n);
        for e in 0..self.n {
            self.respawn(e);
        }
        Ok(self.obs())
    }
    fn step(&mut self, actions: &Matrix) -> Result<StepOut, EnvError> {
        let n = self.n;
        let mut rewards = Matrix::zeros(n, 1);
        let mut amp = Matrix::zeros(n, 8);
        let (mut dones, mut timeouts, mut terminal) = (vec![false; n], vec![false; n], Vec::new());
        for e in 0..n {
            let before = self.frame(e);
            let a = actions.row(e);
            let v = [a[0].clamp(-2.0, 2.0), a[1].clamp(-2.0, 2.0)];
            self.pos[e][0] += DT * v[0];
            self.pos[e][1] += DT * v[1];
            self.vel[e] = v;
            self.t[e] += 1;
            rewards.row_mut(e)[0] = -(v[0] * v[0] + v[1] * v[1]);
            let w = amp.row_mut(e);
            w[..4].copy_from_slice(&before);
            w[4..].copy_from_slice(&self.frame(e));
            if self.t[e] >= self.horizon {
                dones[e] = true;
                timeouts[e] = true;
                let f = self.frame(e).to_vec();
                terminal.push(TerminalObs { env: e, actor: f.clone(), critic: f });
                self.respawn(e);
            }
        }
        Ok(StepOut {
            obs: self.obs(),
            rewards,
            dones,
            timeouts,
            terminal_obs: terminal,
            amp: Some(amp),
            amp_valid: vec![true; n],
            episodes: Vec::new(),
            info: Matrix::zeros(n, 0),
        })
    }
    fn save_state(&self) -> Result<Vec<u8>, EnvError> {
        ToyState::save(&self.pos, &self.vel, &self.t, &self.streams)
    }
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), EnvError> {
        (self.pos, self.vel, self.t, self.streams) = ToyState::load(bytes)?;
        Ok(())
    }
}

/// Reference windows: two frames on the unit circle, counter-clockwise at `OMEGA`.
pub struct CircleExpert;

impl ExpertSource for CircleExpert {
    fn sample(&mut self, n: usize, rng: &mut ChaCha8Rng) -> Result<Matrix, EnvError> {
        let mut m = Matrix::zeros(n, 8);
        for i in 0..n {
            let th: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let w = m.row_mut(i);
            for (k, t) in [th, th + OMEGA * DT].into_iter().enumerate() {
                w[4 * k..4 * k + 4].copy_from_slice(&[t.cos(), t.sin(), -OMEGA * t.sin(), OMEGA * t.cos()]);
            }
        }
        Ok(m)
    }
}

/// AMP toy config: small networks, only the style reward (weight `style`) and a 0.01 effort
/// regularization.
pub fn circle_config(style: f32, seed: u64) -> LearnConfig {
    let mut c = LearnConfig::for_profile(Profile::Paper);
    c.seed = seed;
    c.steps_per_env = 40;
    c.networks.actor_hidden = vec![64, 64];
    c.networks.critic_hidden = vec![64, 64];
    c.amp.hidden = vec![64, 64];
    // The toy keeps the release's exploration σ 1.0 and its U(−1, 1) discriminator layers
    // (the paper profile starts the G1 at σ 0.5 and PyTorch's default init): with PyTorch's
    // init the toy's style reward is too flat to circulate within 100 iterations (measured
    // radial 0.31, speed 0.45 against the bounds 0.25).
    c.networks.init_std = 1.0;
    c.amp.later_layer_init = Some(1.0);
    c.reward.weights = [("effort".to_string(), 0.01)].into();
    // The toys' weights and return thresholds are per step, not per second.
    c.reward.dt_scaled_weights = false;
    c.reward.style = StyleSchedule::Constant { value: style };
    c
}

/// Mean radial error |‖p‖ − 1| and speed error |‖v‖ − OMEGA| of the deterministic policy over
/// steps 10..40 of one episode in 64 fresh envs.
pub fn circle_errors(policy: &InferencePolicy, seed: u64) -> (f32, f32) {
    let mut env = Circle::new(64);
    let mut obs = env.reset(seed).expect("reset");
    let (mut radial, mut speed, mut count) = (0.0f32, 0.0f32, 0.0f32);
    for t in 0..40 {
        let a = policy.act(&obs.actor).expect("act");
        let out = env.step(&a).expect("step");
        if t >= 10 {
            for e in 0..env.n {
                let w = out.amp.as_ref().expect("amp").row(e);
                radial += (norm([w[4], w[5]]) - 1.0).abs();
                speed += (norm([w[6], w[7]]) - OMEGA).abs();
                count += 1.0;
            }
        }
        obs = out.obs;
    }
    (radial / count, speed / count)
}
