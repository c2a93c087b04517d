//! [`RecordingReader`]: opens an MCAP file, lists its channels and metadata, and iterates the
//! decoded messages of one topic — Foxglove protobuf messages back into the `foxglove::messages`
//! structs, JSON messages into any `serde` type.
//!
//! The whole file is read into memory. Messages come in file order, which for recordings of
//! this crate is the order they were logged in.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use foxglove::Encode;
use serde::de::DeserializeOwned;

use crate::error::{RecordError, Result};
use crate::json::JsonSchema;
use crate::provenance::{PROVENANCE_RECORD, Provenance};
use crate::time::Time;

/// One channel (topic) of a recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// Message encoding (`protobuf`, `json`, `cdr`, …).
    pub message_encoding: String,
    /// Schema name, e.g. `foxglove.FrameTransforms` (`None` for schemaless channels).
    pub schema_name: Option<String>,
    /// Schema encoding (`protobuf`, `jsonschema`, …).
    pub schema_encoding: Option<String>,
    /// Number of messages on the channel.
    pub message_count: u64,
}

/// A decoded message with its MCAP header fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamped<T> {
    /// When the message was logged (run-relative for recordings of this crate).
    pub log_time: Time,
    /// When the message was published.
    pub publish_time: Time,
    /// The writer's sequence number.
    pub sequence: u32,
    /// The decoded message.
    pub message: T,
}

/// A named metadata record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MetadataRecord {
    /// Record name, e.g. `provenance`.
    pub name: String,
    /// Its key/value pairs.
    pub entries: BTreeMap<String, String>,
}

/// An opened, validated MCAP recording.
pub struct RecordingReader {
    path: PathBuf,
    bytes: Vec<u8>,
    channels: Vec<ChannelInfo>,
    metadata: Vec<MetadataRecord>,
    schemas: BTreeMap<u16, Vec<u8>>,
    record_limit: usize,
    truncated: bool,
}

impl std::fmt::Debug for RecordingReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingReader")
            .field("path", &self.path)
            .field("size_bytes", &self.bytes.len())
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

impl RecordingReader {
    /// Reads and validates the file at `path`.
    ///
    /// Fails with [`RecordError::NotMcap`] when the file does not start with the MCAP magic,
    /// [`RecordError::Truncated`] when it ends before the closing magic, and
    /// [`RecordError::Corrupt`] when its records or chunks do not parse.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let (path, bytes) = read_file(path.as_ref())?;
        Self::from_bytes(path, bytes)
    }

    /// Validates an in-memory MCAP file; `path` only names it in errors.
    pub fn from_bytes(path: impl Into<PathBuf>, bytes: Vec<u8>) -> Result<Self> {
        let path = path.into();
        check_magic(&path, &bytes)?;
        Self::scanned(path, bytes, false)
    }

    /// Like [`open`](Self::open), but also salvages a truncated file (a robot log whose writer
    /// lost power): every message before the cut is readable, up to and including the
    /// decodable part of the last, incomplete chunk (whose CRC cannot be checked); iteration
    /// ends silently at the cut. [`is_truncated`](Self::is_truncated) tells which case it was.
    pub fn open_truncated(path: impl AsRef<Path>) -> Result<Self> {
        let (path, bytes) = read_file(path.as_ref())?;
        match check_magic(&path, &bytes) {
            Ok(()) => Self::scanned(path, bytes, false),
            Err(RecordError::Truncated { .. }) => Self::scanned(path, bytes, true),
            Err(e) => Err(e),
        }
    }

    /// True when the reader was opened by [`open_truncated`](Self::open_truncated) on a file
    /// that lacks its end.
    pub fn is_truncated(&self) -> bool {
        self.truncated
    }

    fn scanned(path: PathBuf, bytes: Vec<u8>, truncated: bool) -> Result<Self> {
        let scan = Scan::of(&bytes, truncated)
            .map_err(|source| RecordError::Corrupt { path: path.clone(), source })?;
        Ok(RecordingReader {
            path,
            bytes,
            channels: scan.channels,
            metadata: scan.metadata,
            schemas: scan.schemas,
            record_limit: scan.record_limit,
            truncated,
        })
    }

    /// The file this reader was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// All channels, sorted by topic.
    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    /// The channel of `topic`, or [`RecordError::UnknownTopic`] listing the topics present.
    pub fn channel(&self, topic: &str) -> Result<&ChannelInfo> {
        self.channels.iter().find(|c| c.topic == topic).ok_or_else(|| RecordError::UnknownTopic {
            path: self.path.clone(),
            topic: topic.to_owned(),
            available: self.channels.iter().map(|c| c.topic.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// All metadata records in file order.
    pub fn metadata(&self) -> &[MetadataRecord] {
        &self.metadata
    }

    /// The `provenance` record, if the file has one.
    pub fn provenance(&self) -> Result<Option<Provenance>> {
        let Some(record) = self.metadata.iter().find(|m| m.name == PROVENANCE_RECORD) else {
            return Ok(None);
        };
        Provenance::from_entries(&record.entries).map(Some).map_err(|e| RecordError::Metadata {
            path: self.path.clone(),
            record: record.name.clone(),
            reason: e.0,
        })
    }

    /// The JSON Schema stored for a JSON topic.
    pub fn json_schema(&self, topic: &str) -> Result<JsonSchema> {
        let channel = self.expect_channel(topic, None, "jsonschema", "json")?;
        let text = self
            .schemas
            .get(&channel.id)
            .map(|data| String::from_utf8_lossy(data).into_owned())
            .unwrap_or_default();
        JsonSchema::new(channel.schema_name.clone().unwrap_or_default(), text)
    }

    /// The messages of `topic` decoded as the Foxglove type `M`; fails up front unless the
    /// topic's schema is `M`'s (name, `protobuf` schema and message encoding).
    pub fn messages<M>(&self, topic: &str) -> Result<impl Iterator<Item = Result<Stamped<M>>> + '_>
    where
        M: Encode + prost::Message + Default + 'static,
    {
        let schema = M::get_schema().map(|s| s.name).unwrap_or_default();
        let channel_id = self.expect_channel(topic, Some(&schema), "protobuf", "protobuf")?.id;
        Ok(self.decoded(topic, channel_id, |data| M::decode(data).map_err(|e| e.to_string())))
    }

    /// The messages of a JSON topic deserialized into `T` (use `serde_json::Value` for
    /// untyped access). With `schema_name`, the topic's schema must have that name.
    pub fn json_messages<T: DeserializeOwned + 'static>(
        &self,
        topic: &str,
        schema_name: Option<&str>,
    ) -> Result<impl Iterator<Item = Result<Stamped<T>>> + '_> {
        let channel_id = self.expect_channel(topic, schema_name, "jsonschema", "json")?.id;
        Ok(self.decoded(topic, channel_id, |data| serde_json::from_slice(data).map_err(|e| e.to_string())))
    }

    /// Looks `topic` up and checks its schema name (when given) and encodings.
    fn expect_channel(
        &self,
        topic: &str,
        schema_name: Option<&str>,
        schema_encoding: &str,
        message_encoding: &str,
    ) -> Result<&ChannelInfo> {
        let channel = self.channel(topic)?;
        let name_ok = schema_name.is_none_or(|n| channel.schema_name.as_deref() == Some(n));
        let encodings_ok = channel.schema_encoding.as_deref() == Some(schema_encoding)
            && channel.message_encoding == message_encoding;
        if name_ok && encodings_ok {
            return Ok(channel);
        }
        Err(RecordError::SchemaMismatch {
            path: self.path.clone(),
            topic: topic.to_owned(),
            expected: format!(
                "schema `{}` ({schema_encoding}) with {message_encoding} messages",
                schema_name.unwrap_or("<any>")
            ),
            found: format!(
                "schema `{}` ({}) with {} messages",
                channel.schema_name.as_deref().unwrap_or("<none>"),
                channel.schema_encoding.as_deref().unwrap_or("no schema"),
                channel.message_encoding
            ),
        })
    }

    /// Iterates the messages of one channel through `decode`.
    fn decoded<'a, T: 'a>(
        &'a self,
        topic: &str,
        channel_id: u16,
        decode: impl Fn(&[u8]) -> std::result::Result<T, String> + 'a,
    ) -> impl Iterator<Item = Result<Stamped<T>>> + 'a {
        let topic = topic.to_owned();
        message_stream(&self.bytes, self.record_limit, self.truncated).filter_map(move |item| {
            let message = match item {
                Ok(m) => m,
                Err(source) => return Some(Err(self.corrupt(source))),
            };
            if message.channel.id != channel_id {
                return None;
            }
            Some(
                decode(&message.data)
                    .map(|decoded| Stamped {
                        log_time: Time::from_nanos(message.log_time),
                        publish_time: Time::from_nanos(message.publish_time),
                        sequence: message.sequence,
                        message: decoded,
                    })
                    .map_err(|reason| RecordError::Decode {
                        path: self.path.clone(),
                        topic: topic.clone(),
                        sequence: message.sequence,
                        log_time_ns: message.log_time,
                        reason,
                    }),
            )
        })
    }

    fn corrupt(&self, source: mcap::McapError) -> RecordError {
        RecordError::Corrupt { path: self.path.clone(), source }
    }
}

/// The file's path and contents.
fn read_file(path: &Path) -> Result<(PathBuf, Vec<u8>)> {
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        action: "reading recording",
        path: path.to_path_buf(),
        source,
    })?;
    Ok((path.to_path_buf(), bytes))
}

/// A message stream that verifies chunk and data-section CRCs and refuses records longer than
/// `record_limit` bytes, so damaged chunks are reported rather than decoded — and a damaged
/// length field cannot make the decompressor allocate exabytes and abort the process
/// (`mcap::MessageStream` of mcap 0.26 sets no such limit). With `truncated`, the stream
/// needs no end magic or data-section CRC and ends at the first error (the cut).
fn message_stream(
    bytes: &[u8],
    record_limit: usize,
    truncated: bool,
) -> impl Iterator<Item = mcap::McapResult<mcap::Message<'static>>> + '_ {
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_validate_data_section_crc(!truncated)
        .with_skip_end_magic(truncated)
        .with_record_length_limit(record_limit);
    mcap::io::MessageReader::new_with_options(std::io::Cursor::new(bytes), options)
        .take_while(move |item| !(truncated && item.is_err()))
}

/// Distinguishes "not MCAP" (bad leading magic) from "truncated" (no closing magic).
fn check_magic(path: &Path, bytes: &[u8]) -> Result<()> {
    if !bytes.starts_with(mcap::MAGIC) {
        let head: Vec<String> = bytes.iter().take(8).map(|b| format!("{b:02X}")).collect();
        return Err(RecordError::NotMcap {
            path: path.to_path_buf(),
            reason: if bytes.is_empty() {
                "the file is empty".to_owned()
            } else {
                format!("it starts with [{}] instead of the MCAP magic {:02X?}", head.join(" "), mcap::MAGIC)
            },
        });
    }
    if bytes.len() < 2 * mcap::MAGIC.len() || !bytes.ends_with(mcap::MAGIC) {
        return Err(RecordError::Truncated {
            path: path.to_path_buf(),
            reason: format!(
                "{} bytes long and missing the closing MCAP magic (the writer did not finish)",
                bytes.len()
            ),
        });
    }
    Ok(())
}

/// The largest uncompressed chunk accepted (1 GiB; the recorder writes 1 MiB chunks). A
/// damaged size field must give an error, not an allocation of exabytes that aborts the process.
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Channels, schemas and metadata gathered when opening a file.
struct Scan {
    channels: Vec<ChannelInfo>,
    metadata: Vec<MetadataRecord>,
    schemas: BTreeMap<u16, Vec<u8>>,
    /// No record can be longer than the file or the largest uncompressed chunk.
    record_limit: usize,
}

impl Scan {
    /// One pass over the top-level records (metadata, chunk-size sanity; nothing is
    /// decompressed), then channels from the summary section, or from a pass over every message
    /// when the file has no summary or no statistics. A `truncated` file is scanned up to its
    /// cut.
    fn of(bytes: &[u8], truncated: bool) -> mcap::McapResult<Self> {
        let mut scan = Scan {
            channels: Vec::new(),
            metadata: Vec::new(),
            schemas: BTreeMap::new(),
            record_limit: bytes.len(),
        };
        let options = if truncated { mcap::read::Options::IgnoreEndMagic.into() } else { Default::default() };
        for record in mcap::read::LinearReader::new_with_options(bytes, options)? {
            let record = match record {
                Ok(record) => record,
                Err(_) if truncated => break,
                Err(e) => return Err(e),
            };
            match record {
                mcap::records::Record::Chunk { header, .. } => {
                    let size = header.uncompressed_size;
                    if size > MAX_CHUNK_BYTES {
                        return Err(mcap::McapError::ChunkTooLarge(size));
                    }
                    // `size` ≤ 1 GiB fits in usize on every supported platform.
                    scan.record_limit = scan.record_limit.max(size as usize);
                }
                mcap::records::Record::Metadata(m) => {
                    scan.metadata.push(MetadataRecord { name: m.name, entries: m.metadata })
                }
                _ => {}
            }
        }
        let summary = if truncated { None } else { mcap::Summary::read(bytes)? };
        match summary.as_ref().and_then(|s| s.stats.as_ref().map(|stats| (s, stats))) {
            Some((summary, stats)) => {
                for channel in summary.channels.values() {
                    let count = stats.channel_message_counts.get(&channel.id).copied();
                    scan.add_channel(channel, count.unwrap_or(0));
                }
            }
            None => {
                for message in message_stream(bytes, scan.record_limit, truncated) {
                    let message = message?;
                    match scan.channels.iter_mut().find(|c| c.id == message.channel.id) {
                        Some(channel) => channel.message_count += 1,
                        None => scan.add_channel(&message.channel, 1),
                    }
                }
            }
        }
        scan.channels.sort_by(|a, b| a.topic.cmp(&b.topic));
        Ok(scan)
    }

    fn add_channel(&mut self, channel: &mcap::Channel<'_>, message_count: u64) {
        if let Some(schema) = &channel.schema {
            self.schemas.insert(channel.id, schema.data.to_vec());
        }
        self.channels.push(ChannelInfo {
            id: channel.id,
            topic: channel.topic.clone(),
            message_encoding: channel.message_encoding.clone(),
            schema_name: channel.schema.as_ref().map(|s| s.name.clone()),
            schema_encoding: channel.schema.as_ref().map(|s| s.encoding.clone()),
            message_count,
        });
    }
}
