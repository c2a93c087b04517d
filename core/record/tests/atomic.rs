//! The atomic-write guarantee: nothing appears at the destination until `finish` succeeds, and
//! an abandoned recorder leaves no file behind.

use std::path::Path;

use physhsi_record::{Recorder, RecordingReader, Time, Transform, topics};

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("readable dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn write_some(rec: &mut Recorder, steps: u64) {
    for step in 0..steps {
        let t = Transform::new("world", "pelvis", &nalgebra::Isometry3::identity());
        rec.frame_transforms(topics::TF, Time::from_nanos(step), &[t]).expect("write");
    }
}

#[test]
fn dropped_recorder_leaves_no_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.mcap");
    let mut rec = Recorder::create(&path).expect("create");
    write_some(&mut rec, 100);
    // While writing, only the hidden temporary exists; nothing under the final name.
    let during = entries(dir.path());
    assert_eq!(during.len(), 1, "{during:?}");
    assert!(during[0].starts_with(".run.mcap.") && during[0].ends_with(".partial"), "{during:?}");
    assert!(!path.exists());
    drop(rec);
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

#[test]
fn recorder_abandoned_by_a_panic_leaves_no_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("crash.mcap");
    let result = std::panic::catch_unwind(|| {
        let mut rec = Recorder::create(&path).expect("create");
        write_some(&mut rec, 10);
        panic!("simulated crash mid-recording");
    });
    assert!(result.is_err());
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

#[test]
fn finish_replaces_an_existing_file_and_removes_the_temporary() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("out.mcap");
    std::fs::write(&path, b"an older, unrelated file").expect("write old file");
    let mut rec = Recorder::create(&path).expect("create");
    write_some(&mut rec, 3);
    // The old file is untouched until finish.
    assert_eq!(std::fs::read(&path).expect("old file"), b"an older, unrelated file");
    let finished = rec.finish().expect("finish");
    assert_eq!(entries(dir.path()), ["out.mcap"]);
    assert_eq!(finished.size_bytes, std::fs::metadata(&path).expect("stat").len());
    let reader = RecordingReader::open(&path).expect("complete MCAP");
    assert_eq!(reader.channel(topics::TF).expect("tf").message_count, 3);
}

#[test]
fn missing_directory_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("no/such/dir/out.mcap");
    let err = Recorder::create(&path).err().expect("no directory");
    assert!(err.to_string().contains("no/such/dir"), "{err}");
}

#[test]
fn recorder_can_be_moved_to_a_writer_thread() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("thread.mcap");
    let mut rec = Recorder::create(&path).expect("create");
    let handle = std::thread::spawn(move || {
        write_some(&mut rec, 7);
        rec.finish()
    });
    let finished = handle.join().expect("thread").expect("finish");
    assert_eq!(finished.message_count, 7);
    let reader =
        std::thread::spawn(move || RecordingReader::open(&path)).join().expect("thread").expect("open");
    assert_eq!(reader.channel(topics::TF).expect("tf").message_count, 7);
}

#[test]
fn identical_input_gives_byte_identical_files() {
    let dir = tempfile::tempdir().expect("temp dir");
    let write = |name: &str| {
        let path = dir.path().join(name);
        let mut rec = Recorder::create(&path).expect("create");
        write_some(&mut rec, 500);
        let schema = physhsi_record::JsonSchema::new("t.V", r#"{"type":"object"}"#).expect("schema");
        rec.log_json(topics::AUDIT, Time::ZERO, &schema, &serde_json::json!({"a": 1})).expect("json");
        rec.finish().expect("finish");
        std::fs::read(&path).expect("read")
    };
    let first = write("a.mcap");
    let second = write("b.mcap");
    assert_eq!(first, second);
}
