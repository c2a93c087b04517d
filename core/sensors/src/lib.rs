//! Simulated onboard sensors for the G1 and the localization study built on them.
//!
//! * [`scene`]: the scene to render as plain data (planes, boxes, tags with poses), filled by
//!   whoever owns the world state (the simulator, a scripted study, a test);
//! * [`render`]: the head-camera grayscale renderer with real tag36h11 textures, noise and blur;
//! * [`odometry`]: drifting odometry (random walk in position and yaw) with latency;
//! * [`rig`]: torso and camera geometry on the base, and the "can this frame contain the tag"
//!   test;
//! * [`study`]: the paper's localization study (§VI-B) in simulation;
//! * [`sensor_log`]: a perception node's inputs (odometry, camera frames, tracked objects) as
//!   MCAP;
//! * [`replay`]: the estimator run offline on a recorded MCAP log;
//! * [`bench`]: `physhsi bench perception` (kornia against the AprilTag C library);
//! * [`cli`]: the `physhsi perception …` subcommands.
//!
//! Geometry and estimation live in `physhsi-perception`; this crate only produces its inputs.

pub mod bench;
pub mod cli;
pub mod odometry;
pub mod render;
pub mod replay;
pub mod rig;
pub mod scene;
pub mod sensor_log;
pub mod study;
