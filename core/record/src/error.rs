//! The crate's error type: every failure names the file, topic or field and what was expected.

use std::path::PathBuf;

/// Everything that can go wrong while writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// An operating-system I/O failure on a file.
    #[error("{action} `{path}`: {source}")]
    Io {
        /// What was being done (for example "creating temporary recording next to").
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library refused a write.
    #[error("writing recording `{path}`: {source}")]
    Write {
        /// The destination file of the recording.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: mcap::McapError,
    },
    /// A value handed to the recorder is unusable (wrong image size, negative radius, …).
    #[error("invalid {field}: {reason}")]
    InvalidInput {
        /// The argument or field at fault, e.g. `mono8 image \`/camera/image\` pixels`.
        field: String,
        /// What was found and what was expected.
        reason: String,
    },
    /// A topic is used with a schema other than the one it was created with.
    #[error("topic `{topic}` already carries schema `{existing}`; it cannot also carry `{requested}`")]
    TopicSchemaConflict {
        /// The topic.
        topic: String,
        /// The schema the topic was created with.
        existing: String,
        /// The schema of the rejected message.
        requested: String,
    },
    /// A message could not be encoded.
    #[error("encoding a `{schema}` message for topic `{topic}`: {reason}")]
    Encode {
        /// The topic.
        topic: String,
        /// The schema name.
        schema: String,
        /// The encoder's message.
        reason: String,
    },
    /// The file is not an MCAP file at all.
    #[error("`{path}` is not an MCAP recording: {reason}")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Why (for example the first bytes found instead of the MCAP magic).
        reason: String,
    },
    /// The file starts like an MCAP file but ends early (a crashed or interrupted writer).
    #[error("`{path}` is a truncated MCAP recording: {reason}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The file's structure is damaged (bad CRC, broken record, undecodable chunk).
    #[error("`{path}` is a corrupt MCAP recording: {source}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The MCAP library's diagnosis.
        #[source]
        source: mcap::McapError,
    },
    /// The requested topic is not in the file.
    #[error("`{path}` has no topic `{topic}`; its topics are: {available}")]
    UnknownTopic {
        /// The file.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// The topics present, comma-separated.
        available: String,
    },
    /// The topic's schema or encoding is not the one asked for.
    #[error("topic `{topic}` in `{path}` holds {found}, but {expected} was asked for")]
    SchemaMismatch {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Schema name and encodings requested.
        expected: String,
        /// Schema name and encodings present.
        found: String,
    },
    /// One message's bytes do not decode with the topic's schema.
    #[error(
        "decoding message #{sequence} (log time {log_time_ns} ns) on topic `{topic}` in `{path}`: {reason}"
    )]
    Decode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// The message's log time in nanoseconds.
        log_time_ns: u64,
        /// The decoder's message.
        reason: String,
    },
    /// A metadata record is missing a key or holds a malformed value.
    #[error("metadata record `{record}` in `{path}`: {reason}")]
    Metadata {
        /// The file.
        path: PathBuf,
        /// The metadata record's name.
        record: String,
        /// What is wrong.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = RecordError> = std::result::Result<T, E>;

/// Builds an [`RecordError::InvalidInput`].
pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> RecordError {
    RecordError::InvalidInput { field: field.into(), reason: reason.into() }
}
