//! Geometry and estimation for the coarse-to-fine object localization of PhysHSI (paper §IV-A).
//!
//! No physics engine here: everything is plain nalgebra (f32) so that training (simulated state),
//! the simulated sensors and deployment (a real robot log) all call the same code.
//!
//! * [`se3`]: poses in the paper's notation `T_a^b` (pose of frame `b` in frame `a`) and the two
//!   propagation equations.
//! * [`camera`]: the pinhole model built from field of view and resolution, the optical-frame
//!   convention and the D455 mount on `torso_link` (paper and release values).
//! * [`odometry`]: timestamped odometry samples (pose of `base_t` in `base_0`) and a short history
//!   that interpolates the pose at an image timestamp.
//! * [`visibility`]: the "can the camera see the tag" geometry (facing angle, all corners in the
//!   field of view, distance), used by the training-time mask and by the simulated camera.
//! * [`tag`]: the tag36h11 texture layout, the tag-frame and tag-size conventions, and AprilTag
//!   detection with pose on real grayscale pixels (pure-Rust kornia backend, AprilTag 3 C library
//!   as the reference backend).
//! * [`estimator`]: the coarse-to-fine estimator with static and dynamic objects and the grasp
//!   distance threshold ε, producing an [`estimator::ObjectEstimate`].

pub mod camera;
pub mod detect;
pub mod error;
pub mod estimator;
pub mod odometry;
pub mod se3;
pub mod tag;
pub mod visibility;

pub use error::PerceptionError;
