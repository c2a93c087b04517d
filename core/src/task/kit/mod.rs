//! The task kit: building blocks that object-interaction tasks share (the chair, bed and box
//! tasks), so that a task crate keeps only what is its own.
//!
//! - [`random`]: the uniform and rotation draws every randomization uses;
//! - [`forms`]: paper-or-release formula choice and the yaw-error convention;
//! - [`approach`]: r_loco, walking toward a named object;
//! - [`object_mask`]: the coarse-to-fine perception model of a static object;
//! - [`object_observation`]: the 9-D object-pose observation term;
//! - [`overrides`]: config overrides the tasks share (the release's style weight, evaluation starts);
//! - [`placement`]: object placement around the robot and relative to a clip;
//! - [`seat`]: r_sit, sitting on a platform;
//! - [`hybrid_rsi`]: the choice between a reference-state and a default-pose start;
//! - [`termination`]: the pelvis tilt and height limits.

pub mod approach;
pub mod forms;
pub mod hybrid_rsi;
pub mod object_mask;
pub mod object_observation;
pub mod overrides;
pub mod placement;
pub mod random;
pub mod seat;
pub mod termination;
