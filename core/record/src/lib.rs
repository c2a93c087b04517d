//! MCAP recording and reading with Foxglove-compatible schemas.
//!
//! Every recording of the project — simulation runs (`--record`), motion-clip replays, the
//! per-step audit logs of evaluation, the perception replay — is an MCAP file written by
//! [`Recorder`] and read back by [`RecordingReader`]. Messages use the Foxglove well-known
//! schemas (protobuf, the structs of [`foxglove::messages`]) so that Foxglove opens the files
//! with a 3D view, image panels and plots; typed logs are JSON with a JSON Schema.
//!
//! - Time: [`Time`] is run-relative nanoseconds; [`StepClock::POLICY_50HZ`] maps policy steps.
//! - Geometry crosses the API as nalgebra f32 types; [`convert`] does the f64 message side.
//! - Writing is atomic: a temporary file renamed by [`Recorder::finish`].
//!
//! Topics, frames and units the project uses are listed in [`topics`] and `docs/recording.md`.
//!
//! ```
//! use nalgebra::Isometry3;
//! use physhsi_record::messages::FrameTransforms;
//! use physhsi_record::{Recorder, RecordingReader, StepClock, Transform, topics};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let dir = tempfile::tempdir()?;
//! let path = dir.path().join("run.mcap");
//! let clock = StepClock::POLICY_50HZ;
//! let mut recorder = Recorder::create(&path)?;
//! for step in 0..3 {
//!     let pelvis = Isometry3::translation(0.1 * step as f32, 0.0, 0.78);
//!     let tf = [Transform::new(topics::WORLD_FRAME, "pelvis", &pelvis)];
//!     recorder.frame_transforms(topics::TF, clock.at(step), &tf)?;
//! }
//! recorder.finish()?; // only now does `run.mcap` appear
//!
//! let reader = RecordingReader::open(&path)?;
//! let last = reader.messages::<FrameTransforms>(topics::TF)?.last().transpose()?;
//! assert_eq!(last.map(|m| m.log_time.nanos()), Some(40_000_000));
//! # Ok(())
//! # }
//! ```

pub mod bench;
pub mod convert;
mod error;
mod image;
mod json;
mod odometry;
mod provenance;
mod reader;
mod scene;
mod time;
pub mod topics;
mod transform;
mod writer;

pub use error::{RecordError, Result};
pub use foxglove::messages;
pub use image::{ImageFormat, MONO8, Mono8Image, PinholeIntrinsics};
pub use json::JsonSchema;
pub use odometry::OdometrySample;
pub use provenance::{PROVENANCE_RECORD, Provenance};
pub use reader::{ChannelInfo, MetadataRecord, RecordingReader, Stamped};
pub use scene::{Color, Entity, Primitive, Shape};
pub use time::{StepClock, Time};
pub use transform::Transform;
pub use writer::{FinishedRecording, Recorder, RecorderOptions};
