//! The inference-only policy: what running a trained policy needs and nothing else — the env
//! declaration it was trained on (observation schemas, action width and range), the actor,
//! the observation normalizer, how the actor's output becomes an action, and the run's
//! effective configuration. No critic, discriminator or optimizer state.
//!
//! Written by both learners ([`crate::Runner::inference_policy`],
//! [`crate::offpolicy::OffPolicyRunner::inference_policy`]); [`InferencePolicy::load`] also
//! reads either learner's full checkpoint, so evaluation and deployment take any of the three.

use std::path::Path;

use crate::checkpoint::{Reader, Writer};
use crate::env::EnvSpec;
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::mlp::{Mlp, MlpSpec};
use crate::normalizer::Normalizer;

/// What kind of file a container holds (its first field).
pub mod kind {
    /// A PPO run's full checkpoint.
    pub const PPO_CHECKPOINT: &str = "physhsi/ppo-checkpoint";
    /// An off-policy run's full checkpoint.
    pub const OFF_POLICY_CHECKPOINT: &str = "physhsi/off-policy-checkpoint";
    /// An inference-only policy.
    pub const POLICY: &str = "physhsi/policy";
    /// An off-policy run's replay buffer.
    pub const REPLAY: &str = "physhsi/replay-buffer";
}

/// How the actor's output becomes the env action.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionHead {
    /// The output is the action (PPO's Gaussian mean).
    Linear,
    /// `a = scale(tanh(output))` onto each action's `[low, high]` (the off-policy squashed
    /// actor, see [`squash_to_action`]).
    Squashed {
        /// Lowest action per dimension.
        low: Vec<f32>,
        /// Highest action per dimension.
        high: Vec<f32>,
    },
}

/// Maps a squashed output `y ∈ [−1, 1]` onto `[low, high]` so that `y = 0` is action 0 when
/// the range contains it — `y·high` for `y ≥ 0`, `−y·low` below — and linearly (centre ± half
/// width) otherwise. For joint-position actions 0 is the default pose, so an untrained actor
/// holds it (a linear map would start every joint at the middle of its range).
pub fn squash_to_action(y: f32, low: f32, high: f32) -> f32 {
    if low <= 0.0 && high >= 0.0 {
        if y >= 0.0 { y * high } else { -y * low }
    } else {
        0.5 * (low + high) + 0.5 * (high - low) * y
    }
}

/// A trained policy ready to act.
#[derive(Clone, Debug, PartialEq)]
pub struct InferencePolicy {
    /// The env declaration the policy was trained on.
    pub spec: EnvSpec,
    /// The run's effective configuration (TOML).
    pub config: String,
    /// Actor network.
    pub actor: Mlp,
    /// Actor observation normalizer, if the run normalized.
    pub normalizer: Option<Normalizer>,
    /// Output mapping.
    pub head: ActionHead,
    /// Training iterations behind it.
    pub iteration: usize,
    /// Env steps behind it.
    pub env_steps: u64,
}

pub(crate) fn write_mlp(w: &mut Writer, m: &Mlp) {
    w.str(&serde_json::to_string(m.spec()).unwrap_or_default());
    w.f32s(m.params());
}

pub(crate) fn read_mlp(r: &mut Reader<'_>, field: &str, path: &Path) -> Result<Mlp, LearnError> {
    let spec: MlpSpec = serde_json::from_str(&r.str(field)?).map_err(|e| LearnError::Checkpoint {
        path: path.to_path_buf(),
        message: format!("field `{field}`: {e}"),
    })?;
    Mlp::from_params(spec, r.f32s(field)?)
}

pub(crate) fn write_norm(w: &mut Writer, n: &Option<Normalizer>) {
    match n {
        None => w.u64(0),
        Some(n) => {
            w.u64(1);
            w.f64s(&n.mean);
            w.f64s(&n.var);
            w.f64s(&[n.count]);
            w.f32(n.clip);
        }
    }
}

pub(crate) fn read_norm(r: &mut Reader<'_>, field: &str) -> Result<Option<Normalizer>, LearnError> {
    if r.u64(field)? == 0 {
        return Ok(None);
    }
    let (mean, var, count, clip) = (r.f64s(field)?, r.f64s(field)?, r.f64s(field)?, r.f32(field)?);
    Ok(Some(Normalizer { mean, var, count: count.first().copied().unwrap_or(0.0), clip }))
}

/// Reads the kind field of a container and checks it is `want`.
pub(crate) fn expect_kind(r: &mut Reader<'_>, want: &str, path: &Path) -> Result<(), LearnError> {
    let got = r.str("kind")?;
    if got != want {
        return Err(LearnError::Checkpoint {
            path: path.to_path_buf(),
            message: format!("holds a `{got}`, expected a `{want}`"),
        });
    }
    Ok(())
}

impl InferencePolicy {
    /// Actions for raw (unnormalized) actor observations, one row per env.
    pub fn act(&self, actor_obs: &Matrix) -> Result<Matrix, LearnError> {
        let mut x = actor_obs.clone();
        if let Some(n) = &self.normalizer {
            n.apply(&mut x);
        }
        let mut out = self.actor.predict(&x)?;
        if let ActionHead::Squashed { low, high } = &self.head {
            let na = low.len();
            for row in out.data.chunks_exact_mut(na) {
                for ((v, lo), hi) in row.iter_mut().zip(low).zip(high) {
                    *v = squash_to_action(v.tanh(), *lo, *hi);
                }
            }
        }
        Ok(out)
    }

    /// Bytes of the actor's parameters (what the policy's size is made of).
    pub fn parameter_bytes(&self) -> usize {
        4 * self.actor.num_params()
    }

    /// Writes the policy atomically.
    pub fn save(&self, path: &Path) -> Result<(), LearnError> {
        let mut w = Writer::default();
        w.str(kind::POLICY);
        w.str(&self.config);
        w.str(&serde_json::to_string(&self.spec).unwrap_or_default());
        w.u64(self.iteration as u64);
        w.u64(self.env_steps);
        write_mlp(&mut w, &self.actor);
        write_norm(&mut w, &self.normalizer);
        match &self.head {
            ActionHead::Linear => w.u64(0),
            ActionHead::Squashed { low, high } => {
                w.u64(1);
                w.f32s(low);
                w.f32s(high);
            }
        }
        w.write_atomic(path)
    }

    /// Reads a policy file, or extracts the policy from either learner's checkpoint.
    pub fn load(path: &Path) -> Result<Self, LearnError> {
        let kind = {
            let mut r = Reader::open(path)?;
            r.str("kind")?
        };
        match kind.as_str() {
            kind::POLICY => Self::read_policy(path),
            kind::PPO_CHECKPOINT => Ok(crate::resume::Checkpoint::load(path)?.inference_policy()),
            kind::OFF_POLICY_CHECKPOINT => {
                Ok(crate::offpolicy::OffPolicyCheckpoint::load(path)?.inference_policy())
            }
            other => Err(LearnError::Checkpoint {
                path: path.to_path_buf(),
                message: format!("holds a `{other}`, not a policy or a training checkpoint"),
            }),
        }
    }

    fn read_policy(path: &Path) -> Result<Self, LearnError> {
        let mut r = Reader::open(path)?;
        expect_kind(&mut r, kind::POLICY, path)?;
        let bad = |m: String| LearnError::Checkpoint { path: path.to_path_buf(), message: m };
        let config = r.str("config")?;
        let spec: EnvSpec =
            serde_json::from_str(&r.str("env spec")?).map_err(|e| bad(format!("field `env spec`: {e}")))?;
        let iteration = r.u64("iteration")? as usize;
        let env_steps = r.u64("env steps")?;
        let actor = read_mlp(&mut r, "actor", path)?;
        let normalizer = read_norm(&mut r, "normalizer")?;
        let head = match r.u64("action head")? {
            0 => ActionHead::Linear,
            _ => ActionHead::Squashed { low: r.f32s("action low")?, high: r.f32s("action high")? },
        };
        r.finish()?;
        let policy = Self { spec, config, actor, normalizer, head, iteration, env_steps };
        policy.check(path)?;
        Ok(policy)
    }

    /// Checks that the parts fit together (actor widths, normalizer and head sizes).
    fn check(&self, path: &Path) -> Result<(), LearnError> {
        let bad = |m: String| Err(LearnError::Checkpoint { path: path.to_path_buf(), message: m });
        let s = self.actor.spec();
        if s.input != self.spec.actor_obs.dim() || s.output != self.spec.action_dim {
            return bad(format!(
                "actor maps {} → {}, the env declaration has {} observations and {} actions",
                s.input,
                s.output,
                self.spec.actor_obs.dim(),
                self.spec.action_dim
            ));
        }
        if let Some(n) = &self.normalizer
            && n.mean.len() != s.input
        {
            return bad(format!("normalizer has {} features, the actor {}", n.mean.len(), s.input));
        }
        if let ActionHead::Squashed { low, high } = &self.head
            && (low.len() != s.output || high.len() != s.output)
        {
            return bad(format!(
                "action range has {}/{} entries, the actor {} outputs",
                low.len(),
                high.len(),
                s.output
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_squash_keeps_zero_at_zero_and_reaches_both_ends() {
        assert_eq!(squash_to_action(0.0, -2.0, 10.0), 0.0);
        assert_eq!(squash_to_action(1.0, -2.0, 10.0), 10.0);
        assert_eq!(squash_to_action(-1.0, -2.0, 10.0), -2.0);
        assert_eq!(squash_to_action(0.5, -2.0, 10.0), 5.0);
        assert_eq!(squash_to_action(-0.5, -2.0, 10.0), -1.0);
        // A range without 0: linear about its centre.
        assert_eq!(squash_to_action(0.0, 1.0, 3.0), 2.0);
        assert_eq!(squash_to_action(-1.0, 1.0, 3.0), 1.0);
    }
}
