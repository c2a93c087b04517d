//! The off-policy replay buffer: every env's transitions, stored step-major in a ring of f32
//! rows, with what n-step returns and the discriminator need — observations (actor and
//! critic), the squashed action, the unweighted env reward terms, done and truncation flags,
//! the discriminator window and whether it is valid, and the final observations of episodes
//! that ended. Rewards are composed when a batch is drawn, so the style reward always comes
//! from the current discriminator.

use std::collections::BTreeMap;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::env::TerminalObs;
use crate::error::LearnError;
use crate::linalg::Matrix;

/// Widths of one stored transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowLayout {
    /// Actor observation.
    pub actor: usize,
    /// Critic observation.
    pub critic: usize,
    /// Action.
    pub action: usize,
    /// Unweighted reward terms.
    pub terms: usize,
    /// Discriminator window (0 without AMP).
    pub amp: usize,
}

impl RowLayout {
    /// Bytes of one row (f32 values and three flags).
    pub fn row_bytes(&self) -> usize {
        4 * (self.actor + self.critic + self.action + self.terms + self.amp) + 3
    }
}

/// One env step of all envs, as pushed into the buffer.
pub struct StepRecord<'a> {
    /// Actor observations the actions were taken on (`N × actor`).
    pub actor: &'a Matrix,
    /// Critic observations, likewise.
    pub critic: &'a Matrix,
    /// Squashed actions (`N × action`).
    pub actions: &'a Matrix,
    /// Unweighted reward terms (`N × terms`).
    pub terms: &'a Matrix,
    /// Episode ended.
    pub dones: &'a [bool],
    /// Ended by truncation (time-out, blow-up).
    pub timeouts: &'a [bool],
    /// Discriminator windows (`N × amp`), if AMP is on.
    pub amp: Option<&'a Matrix>,
    /// Window validity per env.
    pub amp_valid: &'a [bool],
    /// Final observations of the envs that ended.
    pub terminal: &'a [TerminalObs],
}

/// Where an n-step return bootstraps from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bootstrap {
    /// The episode terminated within the n steps: no bootstrap.
    None,
    /// The observations stored at this row (the state n steps later).
    Row(usize),
    /// The final observations of the episode that was truncated at this row.
    Terminal(usize),
}

/// The rows of one sampled n-step transition.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NStepSample {
    /// The rows of steps t, t+1, …, t+m−1 of one env (m ≤ n), the first being the transition.
    pub rows: Vec<usize>,
    /// What the return bootstraps from after those m steps.
    pub bootstrap: Bootstrap,
}

/// The ring buffer of transitions.
#[derive(Clone, Debug, PartialEq)]
pub struct Transitions {
    /// Row widths.
    pub layout: RowLayout,
    /// Envs per step.
    pub num_envs: usize,
    /// Steps the ring holds.
    pub capacity_steps: usize,
    /// Steps pushed since creation.
    pub steps_pushed: u64,
    actor: Vec<f32>,
    critic: Vec<f32>,
    action: Vec<f32>,
    terms: Vec<f32>,
    amp: Vec<f32>,
    done: Vec<bool>,
    timeout: Vec<bool>,
    amp_valid: Vec<bool>,
    terminal: BTreeMap<usize, (Vec<f32>, Vec<f32>)>,
}

impl Transitions {
    /// A buffer for `num_envs` envs that fits in `mib` MiB (at least `min_steps` steps).
    pub fn with_memory(layout: RowLayout, num_envs: usize, mib: usize, min_steps: usize) -> Self {
        let rows = (mib << 20) / layout.row_bytes().max(1);
        let steps = (rows / num_envs.max(1)).max(min_steps).max(2);
        Self::new(layout, num_envs, steps)
    }

    /// A buffer of `capacity_steps` steps of `num_envs` envs.
    pub fn new(layout: RowLayout, num_envs: usize, capacity_steps: usize) -> Self {
        let rows = num_envs * capacity_steps;
        Self {
            layout,
            num_envs,
            capacity_steps,
            steps_pushed: 0,
            actor: vec![0.0; rows * layout.actor],
            critic: vec![0.0; rows * layout.critic],
            action: vec![0.0; rows * layout.action],
            terms: vec![0.0; rows * layout.terms],
            amp: vec![0.0; rows * layout.amp],
            done: vec![false; rows],
            timeout: vec![false; rows],
            amp_valid: vec![false; rows],
            terminal: BTreeMap::new(),
        }
    }

    /// Transitions stored (rows holding data).
    pub fn len(&self) -> usize {
        (self.steps_pushed.min(self.capacity_steps as u64) as usize) * self.num_envs
    }

    /// `true` before the first push.
    pub fn is_empty(&self) -> bool {
        self.steps_pushed == 0
    }

    fn row(&self, step: u64, env: usize) -> usize {
        (step % self.capacity_steps as u64) as usize * self.num_envs + env
    }

    /// Appends one step of every env, overwriting the oldest step when full.
    pub fn push(&mut self, s: &StepRecord<'_>) -> Result<(), LearnError> {
        let n = self.num_envs;
        let l = self.layout;
        let shape = |m: &Matrix, cols: usize, what: &str| -> Result<(), LearnError> {
            if m.rows != n || m.cols != cols {
                return Err(LearnError::Shape {
                    what: format!("replay push: {what}"),
                    expected: format!("{n}×{cols}"),
                    got: format!("{}×{}", m.rows, m.cols),
                });
            }
            Ok(())
        };
        shape(s.actor, l.actor, "actor observations")?;
        shape(s.critic, l.critic, "critic observations")?;
        shape(s.actions, l.action, "actions")?;
        shape(s.terms, l.terms, "reward terms")?;
        if let Some(a) = s.amp {
            shape(a, l.amp, "discriminator windows")?;
        }
        let first = self.row(self.steps_pushed, 0);
        self.terminal.retain(|r, _| !(first..first + n).contains(r));
        let copy = |dst: &mut Vec<f32>, src: &Matrix, w: usize| {
            dst[first * w..(first + n) * w].copy_from_slice(&src.data);
        };
        copy(&mut self.actor, s.actor, l.actor);
        copy(&mut self.critic, s.critic, l.critic);
        copy(&mut self.action, s.actions, l.action);
        copy(&mut self.terms, s.terms, l.terms);
        if let Some(a) = s.amp {
            copy(&mut self.amp, a, l.amp);
        }
        for e in 0..n {
            self.done[first + e] = s.dones[e];
            self.timeout[first + e] = s.timeouts[e];
            self.amp_valid[first + e] = s.amp.is_some() && s.amp_valid.get(e).copied().unwrap_or(false);
        }
        for t in s.terminal {
            if t.env < n && s.dones[t.env] {
                self.terminal.insert(first + t.env, (t.actor.clone(), t.critic.clone()));
            }
        }
        self.steps_pushed += 1;
        Ok(())
    }

    /// The oldest and newest stored step from which an `n`-step transition can start.
    fn startable(&self, n_step: usize) -> Option<(u64, u64)> {
        let oldest = self.steps_pushed.saturating_sub(self.capacity_steps as u64);
        let newest = self.steps_pushed.checked_sub(1 + n_step as u64)?;
        (newest >= oldest).then_some((oldest, newest))
    }

    /// Whether [`Transitions::sample`] can draw `n_step` transitions.
    pub fn ready(&self, n_step: usize) -> bool {
        self.startable(n_step).is_some()
    }

    /// Draws `count` n-step transitions uniformly over the startable steps and the envs.
    pub fn sample(&self, count: usize, n_step: usize, rng: &mut ChaCha8Rng) -> Vec<NStepSample> {
        let Some((oldest, newest)) = self.startable(n_step) else { return Vec::new() };
        (0..count)
            .map(|_| {
                let step = rng.random_range(oldest..=newest);
                let env = rng.random_range(0..self.num_envs);
                self.chain(step, env, n_step)
            })
            .collect()
    }

    /// The chain of up to `n_step` rows of `env` starting at `step`.
    fn chain(&self, step: u64, env: usize, n_step: usize) -> NStepSample {
        let mut rows = Vec::with_capacity(n_step);
        for k in 0..n_step as u64 {
            let r = self.row(step + k, env);
            rows.push(r);
            if self.done[r] {
                let bootstrap = if self.timeout[r] && self.terminal.contains_key(&r) {
                    Bootstrap::Terminal(r)
                } else {
                    Bootstrap::None
                };
                return NStepSample { rows, bootstrap };
            }
        }
        NStepSample { rows, bootstrap: Bootstrap::Row(self.row(step + n_step as u64, env)) }
    }

    /// Actor observation stored at `row`.
    pub fn actor_obs(&self, row: usize) -> &[f32] {
        &self.actor[row * self.layout.actor..(row + 1) * self.layout.actor]
    }

    /// Critic observation stored at `row`.
    pub fn critic_obs(&self, row: usize) -> &[f32] {
        &self.critic[row * self.layout.critic..(row + 1) * self.layout.critic]
    }

    /// Squashed action stored at `row`.
    pub fn action(&self, row: usize) -> &[f32] {
        &self.action[row * self.layout.action..(row + 1) * self.layout.action]
    }

    /// Reward terms stored at `row`.
    pub fn terms(&self, row: usize) -> &[f32] {
        &self.terms[row * self.layout.terms..(row + 1) * self.layout.terms]
    }

    /// Discriminator window stored at `row`.
    pub fn amp_window(&self, row: usize) -> &[f32] {
        &self.amp[row * self.layout.amp..(row + 1) * self.layout.amp]
    }

    /// Whether the window at `row` is valid.
    pub fn amp_valid(&self, row: usize) -> bool {
        self.amp_valid[row]
    }

    /// Whether the step at `row` ended its episode by a termination (not a truncation).
    pub fn terminated(&self, row: usize) -> bool {
        self.done[row] && !self.timeout[row]
    }

    /// The observations a bootstrap reads: `(actor, critic)`, `None` for [`Bootstrap::None`].
    pub fn bootstrap_obs(&self, b: Bootstrap) -> Option<(&[f32], &[f32])> {
        match b {
            Bootstrap::None => None,
            Bootstrap::Row(r) => Some((self.actor_obs(r), self.critic_obs(r))),
            Bootstrap::Terminal(r) => self.terminal.get(&r).map(|(a, c)| (a.as_slice(), c.as_slice())),
        }
    }

    /// `count` valid discriminator windows drawn uniformly from the stored ones (fewer if
    /// fewer than a handful exist: an empty matrix when none does).
    pub fn sample_windows(&self, count: usize, rng: &mut ChaCha8Rng) -> Matrix {
        let rows = self.len();
        let w = self.layout.amp;
        let mut out = Vec::with_capacity(count * w);
        let mut drawn = 0;
        let mut tries = 0;
        while drawn < count && tries < 8 * count && rows > 0 && w > 0 {
            tries += 1;
            let r = rng.random_range(0..rows);
            if self.amp_valid[r] {
                out.extend_from_slice(self.amp_window(r));
                drawn += 1;
            }
        }
        Matrix { rows: drawn, cols: w, data: out }
    }

    /// Serializes the whole buffer (for a bit-exact resume).
    pub fn write(&self, w: &mut crate::checkpoint::Writer) {
        let l = self.layout;
        for v in [l.actor, l.critic, l.action, l.terms, l.amp, self.num_envs, self.capacity_steps] {
            w.u64(v as u64);
        }
        w.u64(self.steps_pushed);
        for v in [&self.actor, &self.critic, &self.action, &self.terms, &self.amp] {
            w.f32s(v);
        }
        for flags in [&self.done, &self.timeout, &self.amp_valid] {
            w.bytes(&flags.iter().map(|b| u8::from(*b)).collect::<Vec<u8>>());
        }
        w.u64(self.terminal.len() as u64);
        for (row, (a, c)) in &self.terminal {
            w.u64(*row as u64);
            w.f32s(a);
            w.f32s(c);
        }
    }

    /// Reads a buffer written by [`Transitions::write`].
    pub fn read(r: &mut crate::checkpoint::Reader<'_>) -> Result<Self, LearnError> {
        let f = "replay buffer";
        let mut dims = [0usize; 7];
        for d in &mut dims {
            *d = r.u64(f)? as usize;
        }
        let [actor, critic, action, terms, amp, num_envs, capacity_steps] = dims;
        let layout = RowLayout { actor, critic, action, terms, amp };
        let mut t = Transitions::new(layout, num_envs, capacity_steps);
        t.steps_pushed = r.u64(f)?;
        let rows = num_envs * capacity_steps;
        for (dst, w) in [
            (&mut t.actor, actor),
            (&mut t.critic, critic),
            (&mut t.action, action),
            (&mut t.terms, terms),
            (&mut t.amp, amp),
        ] {
            let v = r.f32s(f)?;
            if v.len() != rows * w {
                return Err(LearnError::Shape {
                    what: "replay buffer column".into(),
                    expected: format!("{} values", rows * w),
                    got: format!("{}", v.len()),
                });
            }
            *dst = v;
        }
        for dst in [&mut t.done, &mut t.timeout, &mut t.amp_valid] {
            let v = r.bytes(f)?;
            if v.len() != rows {
                return Err(LearnError::Shape {
                    what: "replay buffer flags".into(),
                    expected: format!("{rows} flags"),
                    got: format!("{}", v.len()),
                });
            }
            *dst = v.iter().map(|b| *b != 0).collect();
        }
        let k = r.u64(f)?;
        for _ in 0..k {
            let row = r.u64(f)? as usize;
            let (a, c) = (r.f32s(f)?, r.f32s(f)?);
            t.terminal.insert(row, (a, c));
        }
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn layout() -> RowLayout {
        RowLayout { actor: 2, critic: 1, action: 1, terms: 1, amp: 2 }
    }

    /// Pushes step `t` of two envs: obs = t (env 0) or 100 + t (env 1); env 1 terminates at
    /// step 3 and is truncated at step 6.
    fn push_step(buf: &mut Transitions, t: usize) {
        let v = |e: usize| (if e == 0 { t } else { 100 + t }) as f32;
        let m = |cols: usize| Matrix { rows: 2, cols, data: (0..2).flat_map(|e| vec![v(e); cols]).collect() };
        let dones = [false, t == 3 || t == 6];
        let timeouts = [false, t == 6];
        let terminal = if dones[1] {
            vec![TerminalObs { env: 1, actor: vec![-1.0, -1.0], critic: vec![-(t as f32)] }]
        } else {
            vec![]
        };
        let amp = m(2);
        let rec = StepRecord {
            actor: &m(2),
            critic: &m(1),
            actions: &m(1),
            terms: &m(1),
            dones: &dones,
            timeouts: &timeouts,
            amp: Some(&amp),
            amp_valid: &[true, t != 4],
            terminal: &terminal,
        };
        buf.push(&rec).unwrap();
    }

    #[test]
    fn n_step_chains_stop_at_episode_ends_and_bootstrap_correctly() {
        let mut buf = Transitions::new(layout(), 2, 16);
        for t in 0..10 {
            push_step(&mut buf, t);
        }
        // Env 0, step 2: three steps, bootstraps from the obs of step 5.
        let c = buf.chain(2, 0, 3);
        assert_eq!(c.rows.len(), 3);
        let Bootstrap::Row(r) = c.bootstrap else { panic!("{c:?}") };
        assert_eq!(buf.critic_obs(r), &[5.0]);
        // Env 1, step 2: steps 2 and 3, terminated at 3 → no bootstrap.
        let c = buf.chain(2, 1, 3);
        assert_eq!((c.rows.len(), c.bootstrap), (2, Bootstrap::None));
        assert!(buf.terminated(c.rows[1]));
        // Env 1, step 5: truncated at 6 → bootstraps from the stored final observation.
        let c = buf.chain(5, 1, 3);
        assert_eq!(c.rows.len(), 2);
        let (_, critic) = buf.bootstrap_obs(c.bootstrap).unwrap();
        assert_eq!(critic, &[-6.0]);
        assert!(!buf.terminated(c.rows[1]));
    }

    #[test]
    fn the_ring_overwrites_the_oldest_steps_and_their_final_observations() {
        let mut buf = Transitions::new(layout(), 2, 4);
        for t in 0..10 {
            push_step(&mut buf, t);
        }
        assert_eq!(buf.len(), 8);
        // Steps 6..=9 remain; only step 6's final observation survives, and starts are ≤ 9 − 3.
        assert_eq!(buf.terminal.len(), 1);
        assert_eq!(buf.startable(3), Some((6, 6)));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for s in buf.sample(50, 3, &mut rng) {
            assert_eq!(buf.critic_obs(s.rows[0])[0] % 100.0, 6.0);
        }
        // Invalid windows (env 1, step 4) are never drawn; with 4 steps kept none is invalid.
        let w = buf.sample_windows(20, &mut rng);
        assert_eq!((w.rows, w.cols), (20, 2));
    }

    #[test]
    fn invalid_windows_are_not_sampled_and_the_buffer_round_trips() {
        let mut buf = Transitions::new(layout(), 2, 8);
        for t in 0..6 {
            push_step(&mut buf, t);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let w = buf.sample_windows(200, &mut rng);
        assert!(w.data.chunks(2).all(|r| r[0] != 104.0), "the invalid window of env 1 step 4 was drawn");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.bin");
        let mut wr = crate::checkpoint::Writer::default();
        buf.write(&mut wr);
        wr.write_atomic(&path).unwrap();
        let mut rd = crate::checkpoint::Reader::open(&path).unwrap();
        let back = Transitions::read(&mut rd).unwrap();
        rd.finish().unwrap();
        assert_eq!(back, buf);
    }

    #[test]
    fn memory_sizing_follows_the_row_width() {
        let l = RowLayout { actor: 585, critic: 126, action: 29, terms: 9, amp: 610 };
        let t = Transitions::with_memory(l, 64, 64, 10);
        let bytes = t.len().max(64 * t.capacity_steps) * l.row_bytes();
        assert!(bytes <= 64 << 20 && bytes > 60 << 20, "{bytes}");
    }
}
