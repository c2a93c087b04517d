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
