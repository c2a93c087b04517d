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
        let err = RecordingReader::from_bytes("cut.mcap", bytes[..keep].to_vec()).expect_err("truncated");
        assert!(matches!(err, RecordError::Truncated { .. }), "keeping {keep} bytes: {err:?}");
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
fn single_byte_damage_never_panics_and_is_caught_in_the_data_section() {
    let bytes = valid_recording();
    let footer = mcap::read::footer(&bytes).expect("valid footer");
    // The data section (header, chunks, message indexes) is CRC-protected up to the data end
    // record (opcode, length, CRC: 13 bytes) that precedes the summary.
    let data_end = usize::try_from(footer.summary_start).expect("small file") - 13;
    let mut missed = Vec::new();
    // Every 5th byte keeps the test fast while covering header, chunks, summary and footer.
    for position in (0..bytes.len()).step_by(5) {
        let mut damaged = bytes.clone();
        damaged[position] ^= 0xFF;
        let rejected = open_and_drain(damaged).is_err();
        if position < data_end && !rejected {
            missed.push(position);
        }
    }
    assert!(missed.is_empty(), "damage at data-section offsets {missed:?} (of {data_end}) went unnoticed");
}

#[test]
fn wrong_topic_or_schema_is_a_clear_error() {
    let reader = RecordingReader::from_bytes("valid.mcap", valid_recording()).expect("valid");
    let err = reader.messages::<RawImage>(topics::TF).err().expect("wrong type");
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("foxglove.RawImage") && text.contains("foxglove.FrameTransforms"), "{text}");
    let err = reader
        .json_messages::<serde_json::Value>(topics::TF, None)
        .err()
        .expect("protobuf topic read as JSON");
    assert!(err.to_string().contains("json messages"), "{err}");
    let err = reader.messages::<FrameTransforms>(topics::AUDIT).err().expect("JSON topic read as protobuf");
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{err:?}");
    let err = reader.messages::<FrameTransforms>("/nope").err().expect("unknown topic");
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
    let first =
        reader.json_messages::<Wrong>(topics::AUDIT, None).expect("JSON topic").next().expect("one message");
    let err = first.expect_err("wrong shape");
    assert!(matches!(err, RecordError::Decode { .. }), "{err:?}");
    assert!(err.to_string().contains("missing_field"), "{err}");
}

#[test]
fn truncated_robot_log_is_salvaged_up_to_the_cut() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("robot.mcap");
    // Small chunks, as a robot logger flushing often would write.
    let options = physhsi_record::RecorderOptions { compress: true, chunk_size_bytes: 2048 };
    let mut rec = physhsi_record::Recorder::create_with(&path, options).expect("create");
    for step in 0..300_u64 {
        let pose = nalgebra::Isometry3::translation(step as f32, 0.0, 0.0);
        rec.frame_transforms(topics::TF, Time::from_nanos(step), &[Transform::new("odom", "pelvis", &pose)])
            .expect("tf");
    }
    rec.finish().expect("finish");
    let bytes = std::fs::read(&path).expect("read");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).expect("write cut file");

    let whole = RecordingReader::open_truncated(&path).expect("complete file");
    assert!(!whole.is_truncated());
    let reader = RecordingReader::open_truncated(&cut).expect("salvaged");
    assert!(reader.is_truncated());
    let xs: Vec<f64> = reader
        .messages::<FrameTransforms>(topics::TF)
        .expect("tf topic")
        .map(|m| m.expect("salvaged messages decode").message.transforms[0].translation.expect("t").x)
        .collect();
    // A prefix of the log survives, in order, with the values that were written.
    assert!(xs.len() > 100 && xs.len() < 300, "{} messages salvaged", xs.len());
    for (step, x) in xs.iter().enumerate() {
        assert_eq!(*x, step as f64);
    }
    assert_eq!(reader.channel(topics::TF).expect("tf").message_count, xs.len() as u64);
    // The strict reader still refuses it.
    assert!(matches!(RecordingReader::open(&cut), Err(RecordError::Truncated { .. })));
}
