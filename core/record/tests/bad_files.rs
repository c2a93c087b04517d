//! Files that are not MCAP, truncated, damaged, or read with the wrong schema give clear errors
//! and never panic.

use physhsi_record::messages::{FrameTransforms, RawImage};
use physhsi_record::{JsonSchema, RecordError, Recorder, RecordingReader, Time, Transform, topics};

/// A small valid recording with a protobuf and a JSON topic, as bytes.
fn valid_recording() -> Vec<u8> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("valid.mcap");
    let schema = JsonSchema::new("test.Value", r#"{"type":"object"}"#).expect("schema");
    let mut rec = Recorder::create(&path).expect("create");
    for step in 0..200_u64 {
        let pose = nalgebra::Isometry3::translation(step as f32 * 0.01, 0.0, 0.8);
        rec.frame_transforms(topics::TF, Time::from_nanos(step), &[Transform::new("world", "pelvis", &pose)])
            .expect("tf");
        rec.log_json(topics::AUDIT, Time::from_nanos(step), &schema, &serde_json::json!({"step": step}))
            .expect("json");
    }
    rec.finish().expect("finish");
    std::fs::read(&path).expect("read back")
}

/// Opens `bytes` and drains every topic, returning the first error.
fn open_and_drain(bytes: Vec<u8>) -> Result<usize, RecordError> {
    let reader = RecordingReader::from_bytes("test.mcap", bytes)?;
    let mut count = reader.messages::<FrameTransforms>(topics::TF)?.count();
    for message in reader.messages::<FrameTransforms>(topics::TF)? {
        message?;
    }
    for message in reader.json_messages::<serde_json::Value>(topics::AUDIT, None)? {
        message?;
        count += 1;
    }
    Ok(count)
}

#[test]
fn valid_file_drains_completely() {
    assert_eq!(open_and_drain(valid_recording()).expect("valid"), 400);
}

#[test]
fn non_mcap_and_empty_files_are_named_as_such() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("notes.txt");
    std::fs::write(&path, "this is a text file, not a recording\n").expect("write");
    let err = RecordingReader::open(&path).expect_err("text file");
    assert!(matches!(err, RecordError::NotMcap { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("notes.txt") && text.contains("MCAP magic"), "{text}");

    let err = RecordingReader::from_bytes("empty.mcap", Vec::new()).expect_err("empty");
    assert!(err.to_string().contains("empty"), "{err}");

    let err = RecordingReader::open(dir.path().join("absent.mcap")).expect_err("missing");
    assert!(matches!(err, RecordError::Io { .. }), "{err:?}");
}

#[test]
fn truncated_files_are_reported_as_truncated() {
    let bytes = valid_recording();
    for keep in [8, 9, 100, bytes.len() / 2, bytes.len() - 1] {
        let err = RecordingReader::from_bytes("cut.mcap", bytes[..keep].to_vec())
            .expect_err("truncated");
        assert!(
            matches!(err, RecordError::Truncated { .. }),
            "keeping {keep} bytes: {err:?}"
        );
        assert!(err.to_string().contains("truncated"), "{err}");
    }
}

#[test]
fn damaged_chunk_is_reported_as_corrupt() {
    let mut bytes = valid_recording();
    // The first chunk starts right after the header record; damage bytes well inside it.
    let middle = bytes.len() / 3;
    for b in &mut bytes[middle..middle + 16] {
        *b ^= 0x5A;
    }
    let err = open_and_drain(bytes).expect_err("damaged chunk");
    assert!(matches!(err, RecordError::Corrupt { .. }), "{err:?}");
}

#[test]
fn single_byte_damage_anywhere_never_panics() {
    let bytes = valid_recording();
    let mut failures = 0;
    // Every 7th byte keeps the test fast while covering header, chunks, summary and footer.
    for position in (0..bytes.len()).step_by(7) {
        let mut damaged = bytes.clone();
        damaged[position] ^= 0xFF;
        if open_and_drain(damaged).is_err() {
            failures += 1;
        }
    }
    // Most positions fall in compressed, CRC-protected chunk data and must be detected.
    let positions = bytes.len().div_ceil(7);
    assert!(
        failures * 2 > positions,
        "only {failures} of {positions} damaged files were rejected"
    );
}

#[test]
fn wrong_topic_or_schema_is_a_clear_error() {
    let reader = RecordingReader::from_bytes("valid.mcap", valid_recording()).expect("valid");
    let err = reader.messages::<RawImage>(topics::TF).err().expect("wrong type");
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("foxglove.RawImage") && text.contains("foxglove.FrameTransforms"),
        "{text}"
    );
    let err = reader
        .json_messages::<serde_json::Value>(topics::TF, None)
        .err()
        .expect("protobuf topic read as JSON");
    assert!(err.to_string().contains("json messages"), "{err}");
    let err = reader
        .messages::<FrameTransforms>(topics::AUDIT)
        .err()
        .expect("JSON topic read as protobuf");
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{err:?}");
    let err = reader
        .messages::<FrameTransforms>("/nope")
        .err()
        .expect("unknown topic");
    let text = err.to_string();
    assert!(text.contains("/nope") && text.contains("/tf") && text.contains("/audit/step"), "{text}");
}

#[test]
fn json_that_does_not_fit_the_type_names_the_message() {
    #[derive(serde::Deserialize, Debug)]
    #[allow(dead_code)] // only decoding is exercised
    struct Wrong {
        missing_field: f64,
    }
    let reader = RecordingReader::from_bytes("valid.mcap", valid_recording()).expect("valid");
    let first = reader
        .json_messages::<Wrong>(topics::AUDIT, None)
        .expect("JSON topic")
        .next()
        .expect("one message");
    let err = first.expect_err("wrong shape");
    assert!(matches!(err, RecordError::Decode { .. }), "{err:?}");
    assert!(err.to_string().contains("missing_field"), "{err}");
}

#[test]
fn files_without_summary_are_read_by_scanning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("nosummary.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).expect("create"));
    let mut writer = mcap::WriteOptions::new()
        .emit_summary_records(false)
        .emit_statistics(false)
        .emit_summary_offsets(false)
        .emit_chunk_indexes(false)
        .emit_metadata_indexes(false)
        .emit_message_indexes(false)
        .create(file)
        .expect("writer");
    let schema = writer.add_schema("test.Value", "jsonschema", b"{}").expect("schema");
    let channel = writer
        .add_channel(schema, "/values", "json", &Default::default())
        .expect("channel");
    for k in 0..4_u32 {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k,
            log_time: u64::from(k),
            publish_time: u64::from(k),
        };
        writer
            .write_to_known_channel(&header, format!("{{\"k\":{k}}}").as_bytes())
            .expect("message");
    }
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "run".into(),
            metadata: [("seed".to_string(), "3".to_string())].into(),
        })
        .expect("metadata");
    writer.finish().expect("finish");
    drop(writer);

    let reader = RecordingReader::open(&path).expect("open");
    let channel = reader.channel("/values").expect("channel found by scanning");
    assert_eq!(channel.message_count, 4);
    assert_eq!(reader.metadata()[0].entries["seed"], "3");
    let ks: Vec<u64> = reader
        .json_messages::<serde_json::Value>("/values", Some("test.Value"))
        .expect("topic")
        .map(|m| m.expect("decodes").message["k"].as_u64().expect("k"))
        .collect();
    assert_eq!(ks, [0, 1, 2, 3]);
}
