//! [`Recorder`]: writes an MCAP file with zstd-compressed chunks, atomically.
//!
//! The file is written under a hidden temporary name next to the destination
//! (`.<name>.<random>.partial`) and renamed onto the destination by [`Recorder::finish`]. A
//! recorder dropped without `finish` (an error, a panic) deletes its temporary file; after a hard
//! kill or power loss the hidden `.partial` file may remain, but the destination is never
//! touched, so a file at the destination is always complete.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::messages::{PoseInFrame, PosesInFrame, SceneEntityDeletion, SceneUpdate};
use foxglove::{Encode, Schema};
use nalgebra::Isometry3;
use serde::Serialize;
use tempfile::NamedTempFile;

use crate::convert::pose_to_foxglove;
use crate::error::{RecordError, Result, invalid};
use crate::image::{ImageFormat, PinholeIntrinsics, check_mono8_len};
use crate::json::JsonSchema;
use crate::odometry::OdometrySample;
use crate::provenance::{PROVENANCE_RECORD, Provenance};
use crate::scene::Entity;
use crate::time::Time;
use crate::transform::Transform;

/// Tuning of the MCAP writer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecorderOptions {
    /// Compress chunks with zstd (on by default).
    pub compress: bool,
    /// Target uncompressed chunk size in bytes (default 1 MiB); smaller chunks lose less on a
    /// crash of a streaming reader and seek faster, larger ones compress better.
    pub chunk_size_bytes: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions { compress: true, chunk_size_bytes: 1 << 20 }
    }
}

/// What [`Recorder::finish`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FinishedRecording {
    /// The destination file.
    pub path: PathBuf,
    /// Number of messages written.
    pub message_count: u64,
    /// Number of channels (topics).
    pub channel_count: usize,
    /// File size in bytes.
    pub size_bytes: u64,
}

struct ChannelEntry {
    id: u16,
    schema_name: String,
}

/// Writes one MCAP recording; see the module documentation for the atomic-write guarantee.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<NamedTempFile>>,
    destination: PathBuf,
    channels: HashMap<String, ChannelEntry>,
    scene_ids: HashMap<String, BTreeSet<String>>,
    sequence: u32,
    message_count: u64,
    scratch: Vec<u8>,
}

impl Recorder {
    /// Starts a recording that will appear at `path` when [`finish`](Self::finish) succeeds.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        Self::create_with(path, RecorderOptions::default())
    }

    /// [`create`](Self::create) with explicit writer options.
    pub fn create_with(path: impl AsRef<Path>, options: RecorderOptions) -> Result<Self> {
        let destination = path.as_ref().to_path_buf();
        let file_name = destination
            .file_name()
            .ok_or_else(|| invalid("recording path", format!("`{}` names no file", destination.display())))?
            .to_string_lossy()
            .into_owned();
        let parent = match destination.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let temp = tempfile::Builder::new()
            .prefix(&format!(".{file_name}."))
            .suffix(".partial")
            .tempfile_in(&parent)
            .map_err(|source| RecordError::Io {
                action: "creating a temporary recording in",
                path: parent.clone(),
                source,
            })?;
        let library = format!("physhsi-record/{} {}", env!("CARGO_PKG_VERSION"), mcap::LIBRARY_IDENTIFIER);
        let writer = mcap::WriteOptions::new()
            .compression(options.compress.then_some(mcap::Compression::Zstd))
            .chunk_size(Some(options.chunk_size_bytes))
            // Compress on the calling thread: no extra threads competing with the simulation,
            // and byte-identical files for identical input on any machine.
            .compression_threads(0)
            .library(library)
            .create(BufWriter::new(temp))
            .map_err(|source| RecordError::Write { path: destination.clone(), source })?;
        Ok(Recorder {
            writer,
            destination,
            channels: HashMap::new(),
            scene_ids: HashMap::new(),
            sequence: 0,
            message_count: 0,
            scratch: Vec::new(),
        })
    }

    /// The destination path.
    pub fn path(&self) -> &Path {
        &self.destination
    }

    /// Writes any Foxglove well-known message (or other [`Encode`] type) on `topic`.
    ///
    /// The topic is created with the message's schema on first use; logging a different schema
    /// on it later is an error.
    pub fn log<M: Encode>(&mut self, topic: &str, time: Time, message: &M) -> Result<()> {
        let schema = M::get_schema().ok_or_else(|| {
            invalid(
                format!("message for topic `{topic}`"),
                "its type declares no schema; Foxglove could not decode it",
            )
        })?;
        let channel = self.channel(topic, &schema, &M::get_message_encoding())?;
        self.scratch.clear();
        message.encode(&mut self.scratch).map_err(|e| RecordError::Encode {
            topic: topic.to_owned(),
            schema: schema.name.clone(),
            reason: e.to_string(),
        })?;
        self.write_scratch(channel, time)
    }

    /// Writes `value` as a JSON message on `topic` with `schema` (typed audit logs, statistics).
    pub fn log_json<T: Serialize + ?Sized>(
        &mut self,
        topic: &str,
        time: Time,
        schema: &JsonSchema,
        value: &T,
    ) -> Result<()> {
        let fox_schema = Schema::new(schema.name(), "jsonschema", schema.text().as_bytes().to_vec());
        let channel = self.channel(topic, &fox_schema, "json")?;
        self.scratch.clear();
        serde_json::to_writer(&mut self.scratch, value).map_err(|e| RecordError::Encode {
            topic: topic.to_owned(),
            schema: schema.name().to_owned(),
            reason: e.to_string(),
        })?;
        self.write_scratch(channel, time)
    }

    /// Writes a set of frame transforms as one `foxglove.FrameTransforms` message.
    pub fn frame_transforms(&mut self, topic: &str, time: Time, transforms: &[Transform]) -> Result<()> {
        let message = foxglove::messages::FrameTransforms {
            transforms: transforms.iter().map(|t| t.to_foxglove(time)).collect(),
        };
        self.log(topic, time, &message)
    }

    /// Adds or replaces `entities` and deletes the entities with ids `deleted` on `topic`
    /// (one `foxglove.SceneUpdate`; deletions apply first).
    pub fn scene_update(
        &mut self,
        topic: &str,
        time: Time,
        entities: &[Entity],
        deleted: &[&str],
    ) -> Result<()> {
        let update = SceneUpdate {
            deletions: deleted
                .iter()
                .map(|id| SceneEntityDeletion {
                    timestamp: Some(time.to_foxglove()),
                    r#type: foxglove::messages::scene_entity_deletion::Type::MatchingId as i32,
                    id: (*id).to_owned(),
                })
                .collect(),
            entities: entities.iter().map(|e| e.to_foxglove(time)).collect::<Result<_>>()?,
        };
        self.log(topic, time, &update)?;
        let ids = self.scene_ids.entry(topic.to_owned()).or_default();
        for id in deleted {
            ids.remove(*id);
        }
        ids.extend(entities.iter().map(|e| e.id.clone()));
        Ok(())
    }

    /// Publishes the complete set of visible entities on `topic`: entities published earlier on
    /// this topic whose ids are absent from `entities` (hidden objects) are deleted.
    pub fn scene_snapshot(&mut self, topic: &str, time: Time, entities: &[Entity]) -> Result<()> {
        let visible: BTreeSet<&str> = entities.iter().map(|e| e.id.as_str()).collect();
        let hidden: Vec<String> = self
            .scene_ids
            .get(topic)
            .map(|ids| ids.iter().filter(|id| !visible.contains(id.as_str())).cloned().collect())
            .unwrap_or_default();
        let hidden_refs: Vec<&str> = hidden.iter().map(String::as_str).collect();
        self.scene_update(topic, time, entities, &hidden_refs)
    }

    /// Writes an 8-bit grayscale image (`foxglove.RawImage`, `mono8`); `pixels` is row-major,
    /// top row first, exactly `width · height` bytes.
    pub fn mono8_image(
        &mut self,
        topic: &str,
        time: Time,
        frame_id: &str,
        width: u32,
        height: u32,
        pixels: &[u8],
    ) -> Result<()> {
        check_mono8_len(width, height, pixels.len(), &format!("mono8 image for topic `{topic}`"))?;
        let message = foxglove::messages::RawImage {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            width,
            height,
            encoding: crate::image::MONO8.to_owned(),
            step: width,
            data: pixels.to_vec().into(),
        };
        self.log(topic, time, &message)
    }

    /// Writes an already encoded JPEG or PNG image (`foxglove.CompressedImage`); the data must
    /// start with the format's file signature.
    pub fn compressed_image(
        &mut self,
        topic: &str,
        time: Time,
        frame_id: &str,
        format: ImageFormat,
        data: &[u8],
    ) -> Result<()> {
        format.check(data, &format!("compressed image for topic `{topic}`"))?;
        let message = foxglove::messages::CompressedImage {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            data: data.to_vec().into(),
            format: format.name().to_owned(),
        };
        self.log(topic, time, &message)
    }

    /// Writes a pinhole calibration for the camera frame `frame_id`.
    pub fn camera_calibration(
        &mut self,
        topic: &str,
        time: Time,
        frame_id: &str,
        intrinsics: &PinholeIntrinsics,
    ) -> Result<()> {
        let message = intrinsics.to_calibration(time, frame_id)?;
        self.log(topic, time, &message)
    }

    /// Writes one pose in `frame_id` (`foxglove.PoseInFrame`).
    pub fn pose(&mut self, topic: &str, time: Time, frame_id: &str, pose: &Isometry3<f32>) -> Result<()> {
        let message = PoseInFrame {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            pose: Some(pose_to_foxglove(pose)),
        };
        self.log(topic, time, &message)
    }

    /// Writes several poses in `frame_id` (`foxglove.PosesInFrame`), e.g. a trajectory.
    pub fn poses(&mut self, topic: &str, time: Time, frame_id: &str, poses: &[Isometry3<f32>]) -> Result<()> {
        let message = PosesInFrame {
            timestamp: Some(time.to_foxglove()),
            frame_id: frame_id.to_owned(),
            poses: poses.iter().map(pose_to_foxglove).collect(),
        };
        self.log(topic, time, &message)
    }

    /// Writes an odometry sample (`foxglove.Odometry`).
    pub fn odometry(&mut self, topic: &str, time: Time, sample: &OdometrySample) -> Result<()> {
        self.log(topic, time, &sample.to_foxglove(time))
    }

    /// Writes a named MCAP metadata record of string key/value pairs.
    pub fn metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<()> {
        let record = mcap::records::Metadata { name: name.to_owned(), metadata: entries.clone() };
        self.writer
            .write_metadata(&record)
            .map_err(|source| RecordError::Write { path: self.destination.clone(), source })
    }

    /// Writes the `provenance` metadata record.
    pub fn provenance(&mut self, provenance: &Provenance) -> Result<()> {
        let entries = provenance.to_entries().map_err(|e| invalid("provenance", e.0))?;
        self.metadata(PROVENANCE_RECORD, &entries)
    }

    /// Completes the file (summary, index, footer), flushes it to disk and renames it onto the
    /// destination, replacing any file there.
    pub fn finish(mut self) -> Result<FinishedRecording> {
        let destination = self.destination.clone();
        let write_error = |source| RecordError::Write { path: destination.clone(), source };
        self.writer.finish().map_err(write_error)?;
        let io_error = |action, source| RecordError::Io { action, path: destination.clone(), source };
        let temp = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| io_error("flushing recording", e.into_error()))?;
        temp.as_file().sync_all().map_err(|e| io_error("syncing recording", e))?;
        let file = temp
            .persist(&destination)
            .map_err(|e| io_error("renaming the finished recording onto", e.error))?;
        let size_bytes = file.metadata().map_err(|e| io_error("reading the size of", e))?.len();
        Ok(FinishedRecording {
            path: destination,
            message_count: self.message_count,
            channel_count: self.channels.len(),
            size_bytes,
        })
    }

    /// The channel id for `topic`, creating schema and channel on first use.
    fn channel(&mut self, topic: &str, schema: &Schema, message_encoding: &str) -> Result<u16> {
        if let Some(entry) = self.channels.get(topic) {
            if entry.schema_name != schema.name {
                return Err(RecordError::TopicSchemaConflict {
                    topic: topic.to_owned(),
                    existing: entry.schema_name.clone(),
                    requested: schema.name.clone(),
                });
            }
            return Ok(entry.id);
        }
        if topic.is_empty() {
            return Err(invalid("topic", "got an empty topic name"));
        }
        let write_error = |source| RecordError::Write { path: self.destination.clone(), source };
        let schema_id =
            self.writer.add_schema(&schema.name, &schema.encoding, &schema.data).map_err(write_error)?;
        let id = self
            .writer
            .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
            .map_err(write_error)?;
        self.channels.insert(topic.to_owned(), ChannelEntry { id, schema_name: schema.name.clone() });
        Ok(id)
    }

    fn write_scratch(&mut self, channel_id: u16, time: Time) -> Result<()> {
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time.nanos(),
            publish_time: time.nanos(),
        };
        self.writer
            .write_to_known_channel(&header, &self.scratch)
            .map_err(|source| RecordError::Write { path: self.destination.clone(), source })?;
        self.sequence = self.sequence.wrapping_add(1);
        self.message_count += 1;
        Ok(())
    }
}
