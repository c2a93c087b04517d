//! Learning core of physhsi, written on faer with hand-derived gradients:
//!
//! * [`mlp`]: MLP with cached activations and explicit backward; [`adam`]: Adam + gradient
//!   clipping; [`normalizer`]: running mean/variance;
//! * [`penalty`]: the AMP gradient penalty and its exact parameter gradient (double backward);
//! * [`losses`]: PPO, value, L2C2 and discriminator losses with their output gradients;
//! * [`policy`]: Gaussian actor with a single or dual critic; [`discriminator`]: AMP
//!   discriminator, style reward, replay buffer; [`gae`]; [`reward`]: reward composition;
//! * [`offpolicy`]: the off-policy AMP learner (replay, twin critics, squashed actor);
//!   [`inference`]: the inference-only policy both learners export, [`onnx`]: its ONNX export;
//! * [`env`]: the [`env::VecEnv`] trait tasks implement, [`config`]: TOML configuration with
//!   paper and official profiles.
//!
//! Every gradient is checked against f64 finite differences (see the `gradcheck` tests).

pub mod activation;
pub mod adam;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod discriminator;
pub mod env;
pub mod error;
pub mod gae;
pub mod inference;
pub mod linalg;
pub mod logger;
pub mod losses;
pub mod mlp;
pub mod normalizer;
pub mod offpolicy;
pub mod onnx;
pub mod penalty;
pub mod policy;
pub mod ppo;
pub mod real;
pub mod resume;
pub mod reward;
pub mod runner;

#[cfg(test)]
mod gradcheck;

pub use config::{LearnConfig, Profile};
pub use env::{
    EnvError, EnvSpec, EpisodeSummary, ExpertSource, ObsSchema, Observations, ReferenceActions, RewardGroup,
    RewardTerm, StepOut, TerminalObs, VecEnv,
};
pub use error::LearnError;
pub use inference::InferencePolicy;
pub use linalg::Matrix;
pub use logger::IterationLog;
pub use offpolicy::OffPolicyRunner;
pub use resume::Checkpoint;
pub use runner::Runner;
