//! The Unitree G1 humanoid on rapier: model loading, the release's explicit PD actuation, scene
//! objects, state read/write, blow-up detection, domain randomization and batched deterministic
//! stepping.

mod convert;
pub mod error;
pub mod model;

pub use error::{Result, SimError};
pub use model::{
    Body, CollisionGroup, DefaultPose, G1Model, JointArray, JointSpec, Link, ModelOptions,
    RobotCollider, NUM_JOINTS,
};
