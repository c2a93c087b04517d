//! Files written by other MCAP writers (robot logs, other tools): no summary section, lz4
//! chunks, unchunked messages — all read by the same `RecordingReader`.

use physhsi_record::messages::PoseInFrame;
use physhsi_record::{RecordingReader, convert};

/// Writes four `/values` JSON messages and a `run` metadata record with `options`.
fn write_json_file(path: &std::path::Path, options: mcap::WriteOptions) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let mut writer = options.create(file).expect("writer");
    let schema = writer.add_schema("test.Value", "jsonschema", b"{}").expect("schema");
    let channel = writer.add_channel(schema, "/values", "json", &Default::default()).expect("channel");
    for k in 0..4_u32 {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k,
            log_time: u64::from(k),
            publish_time: u64::from(k),
        };
        writer.write_to_known_channel(&header, format!("{{\"k\":{k}}}").as_bytes()).expect("message");
    }
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "run".into(),
            metadata: [("seed".to_string(), "3".to_string())].into(),
        })
        .expect("metadata");
    writer.finish().expect("finish");
}

fn assert_reads_back(path: &std::path::Path) {
    let reader = RecordingReader::open(path).expect("open");
    let channel = reader.channel("/values").expect("channel");
    assert_eq!(channel.message_count, 4);
    assert_eq!(reader.metadata()[0].entries["seed"], "3");
    let ks: Vec<u64> = reader
        .json_messages::<serde_json::Value>("/values", Some("test.Value"))
        .expect("topic")
        .map(|m| m.expect("decodes").message["k"].as_u64().expect("k"))
        .collect();
    assert_eq!(ks, [0, 1, 2, 3]);
}

#[test]
fn files_without_summary_are_read_by_scanning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("nosummary.mcap");
    let options = mcap::WriteOptions::new()
        .emit_summary_records(false)
        .emit_statistics(false)
        .emit_summary_offsets(false)
        .emit_chunk_indexes(false)
        .emit_metadata_indexes(false)
        .emit_message_indexes(false);
    write_json_file(&path, options);
    assert!(
        mcap::Summary::read(&std::fs::read(&path).expect("read"))
            .expect("parses")
            .is_none_or(|s| s.stats.is_none() && s.channels.is_empty()),
        "the fixture must really lack a summary"
    );
    assert_reads_back(&path);
}

#[test]
fn lz4_and_unchunked_files_are_read() {
    let dir = tempfile::tempdir().expect("temp dir");
    let lz4 = dir.path().join("lz4.mcap");
    write_json_file(&lz4, mcap::WriteOptions::new().compression(Some(mcap::Compression::Lz4)));
    assert_reads_back(&lz4);
    let plain = dir.path().join("plain.mcap");
    write_json_file(&plain, mcap::WriteOptions::new().use_chunks(false));
    assert_reads_back(&plain);
}

#[test]
fn foreign_writers_with_foxglove_schemas_are_read() {
    // A pose written by plain mcap with the Foxglove schema, as a robot-side tool would.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sdk.mcap");
    let pose = nalgebra::Isometry3::translation(1.0, 2.0, 3.0);
    let mut writer =
        mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&path).expect("create")))
            .expect("writer");
    let schema = <PoseInFrame as foxglove::Encode>::get_schema().expect("schema");
    let schema_id = writer.add_schema(&schema.name, &schema.encoding, &schema.data).expect("schema");
    let channel = writer.add_channel(schema_id, "/pose", "protobuf", &Default::default()).expect("channel");
    let message = PoseInFrame {
        timestamp: None,
        frame_id: "odom".into(),
        pose: Some(convert::pose_to_foxglove(&pose)),
    };
    let mut data = Vec::new();
    foxglove::Encode::encode(&message, &mut data).expect("encode");
    let header =
        mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 5, publish_time: 5 };
    writer.write_to_known_channel(&header, &data).expect("write");
    writer.finish().expect("finish");
    drop(writer);

    let reader = RecordingReader::open(&path).expect("open");
    let back: Vec<_> =
        reader.messages::<PoseInFrame>("/pose").expect("topic").map(|m| m.expect("decodes")).collect();
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].log_time.nanos(), 5);
    let decoded = convert::pose_from_foxglove(&back[0].message.pose.expect("pose")).expect("valid");
    assert_eq!(decoded.translation.vector, pose.translation.vector);
}
