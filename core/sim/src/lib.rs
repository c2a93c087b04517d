//! The Unitree G1 humanoid on rapier: model loading, the release's explicit PD actuation, scene
//! objects, rough ground, state read/write, blow-up detection, domain randomization and batched
//! deterministic stepping.

mod actuation;
pub mod assist;
pub mod batch;
pub mod bench;
pub mod config;
mod convert;
pub mod error;
pub mod model;
pub mod picture;
pub mod randomization;
pub mod terrain;
pub mod world;

pub use assist::{PelvisHarness, UprightAssist};
pub use batch::{BatchStats, SimBatch, env_rng};
pub use config::{BlowUpThresholds, FrictionModel, PdIntegration, Profile, SimConfig};
pub use error::{Result, SimError};
pub use model::{
    Body, CollisionGroup, DefaultPose, G1Model, JointArray, JointSpec, Link, ModelOptions, NUM_JOINTS,
    RobotCollider,
};
pub use randomization::{DomainRandomization, EpisodeParams, OffsetMode, Range};
pub use terrain::{HeightMap, RoughTerrain};
pub use world::{
    BlowUp, LIFT_TOLERANCE_M, MotorCommand, ObjectId, ObjectState, RobotState, RobotStateWrite,
    ShapeInstance, ShapeKind, StepHealth, World,
};
