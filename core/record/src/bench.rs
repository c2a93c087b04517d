//! The crate's benchmark: recording throughput for a G1-like 50 Hz stream, and read-back speed.
//!
//! One "step" is what a simulation run records per policy step and environment: one
//! `FrameTransforms` with `links` transforms, one `SceneUpdate` snapshot with `objects` boxes
//! and one JSON audit record. A second measurement writes 1 000 small JSON messages, the case
//! `rust_stack.md` §4 timed with plain mcap 0.26 (6.0 ms). Run it in release (`physhsi bench record`, or
//! `cargo test --release -p physhsi-record --lib bench -- --ignored --nocapture`).

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::error::{RecordError, Result};
use crate::json::JsonSchema;
use crate::messages::{FrameTransforms, SceneUpdate};
use crate::reader::RecordingReader;
use crate::scene::{Color, Entity, Primitive, Shape};
use crate::time::StepClock;
use crate::topics;
use crate::transform::Transform;
use crate::writer::Recorder;

/// What to record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BenchConfig {
    /// Number of 50 Hz steps.
    pub steps: u64,
    /// Transforms per step (the G1 has 30 bodies).
    pub links: usize,
    /// Scene boxes per step.
    pub objects: usize,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig { steps: 5_000, links: 30, objects: 4 }
    }
}

/// Measured throughput.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// Steps recorded.
    pub steps: u64,
    /// Messages written (3 per step).
    pub messages: u64,
    /// Recording rate, steps per second of wall time (including `finish`).
    pub write_steps_per_s: f64,
    /// Read-back and decode rate of the transform and scene topics, steps per second.
    pub read_steps_per_s: f64,
    /// Compressed file size per step, bytes.
    pub bytes_per_step: f64,
    /// Writing 1 000 small JSON messages (`{"step", "value"}`) and finishing the file, ms.
    pub json_1000_ms: f64,
}

#[derive(Serialize, schemars::JsonSchema)]
struct BenchValue {
    step: u64,
    value: f64,
}

#[derive(Serialize, schemars::JsonSchema)]
struct BenchAudit {
    step: u64,
    pelvis_height_m: f32,
    reward_terms: BTreeMap<String, f32>,
}

/// Records `config.steps` steps into a temporary file, reads them back, and times both.
pub fn run(config: &BenchConfig) -> Result<BenchReport> {
    let dir = tempfile::tempdir().map_err(|source| RecordError::Io {
        action: "creating a temporary directory for the benchmark in",
        path: std::env::temp_dir(),
        source,
    })?;
    let path = dir.path().join("bench.mcap");
    let schema = JsonSchema::derive::<BenchAudit>("physhsi.BenchAudit")?;
    let clock = StepClock::POLICY_50HZ;
    let start = Instant::now();
    let mut recorder = Recorder::create(&path)?;
    for step in 0..config.steps {
        let s = step as f32 * 0.02;
        let transforms: Vec<Transform> = (0..config.links)
            .map(|link| {
                let pose = Isometry3::from_parts(
                    Translation3::new(s, 0.01 * link as f32, 0.8 + 0.1 * s.sin()),
                    UnitQuaternion::from_euler_angles(0.1 * s, 0.05 * link as f32, s),
                );
                Transform::new("world", format!("link_{link}"), &pose)
            })
            .collect();
        recorder.frame_transforms(topics::TF, clock.at(step), &transforms)?;
        let entities: Vec<Entity> = (0..config.objects)
            .map(|k| {
                Entity::new(format!("object_{k}"), topics::WORLD_FRAME).with(Primitive::new(
                    Shape::Box { size: Vector3::new(0.4, 0.3, 0.25) },
                    Isometry3::translation(k as f32, s, 0.125),
                    Color::CARDBOARD,
                ))
            })
            .collect();
        recorder.scene_snapshot(topics::SCENE, clock.at(step), &entities)?;
        let audit = BenchAudit {
            step,
            pelvis_height_m: 0.78 - 0.01 * s,
            reward_terms: BTreeMap::from([
                ("sit_height".to_string(), s.cos()),
                ("torque".to_string(), -0.01 * s),
            ]),
        };
        recorder.log_json(topics::AUDIT, clock.at(step), &schema, &audit)?;
    }
    let finished = recorder.finish()?;
    let write_s = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let reader = RecordingReader::open(&path)?;
    let mut decoded = 0_u64;
    for message in reader.messages::<FrameTransforms>(topics::TF)? {
        decoded += u64::from(message?.message.transforms.len() == config.links);
    }
    for message in reader.messages::<SceneUpdate>(topics::SCENE)? {
        message?;
    }
    let read_s = start.elapsed().as_secs_f64();
    if decoded != config.steps {
        return Err(crate::error::invalid(
            "benchmark read-back",
            format!("decoded {decoded} complete transform messages, wrote {}", config.steps),
        ));
    }
    let json_1000_ms = json_1000(&dir.path().join("json.mcap"))? * 1e3;
    let steps = config.steps as f64;
    Ok(BenchReport {
        steps: config.steps,
        messages: finished.message_count,
        write_steps_per_s: steps / write_s,
        read_steps_per_s: steps / read_s,
        bytes_per_step: finished.size_bytes as f64 / steps,
        json_1000_ms,
    })
}

/// Seconds to write 1 000 small JSON messages to `path` and finish the file.
fn json_1000(path: &std::path::Path) -> Result<f64> {
    let schema = JsonSchema::derive::<BenchValue>("physhsi.BenchValue")?;
    let start = Instant::now();
    let mut recorder = Recorder::create(path)?;
    for step in 0..1_000_u64 {
        let value = BenchValue { step, value: step as f64 * 0.5 };
        recorder.log_json("/values", StepClock::POLICY_50HZ.at(step), &schema, &value)?;
    }
    recorder.finish()?;
    Ok(start.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_benchmark_round_trips() {
        let report = run(&BenchConfig { steps: 20, links: 3, objects: 2 }).expect("benchmark runs");
        assert_eq!(report.steps, 20);
        assert_eq!(report.messages, 60);
        assert!(report.bytes_per_step > 0.0);
        assert!(report.json_1000_ms > 0.0);
    }

    #[test]
    #[ignore = "benchmark: run in release with --ignored --nocapture"]
    fn bench_record_default() {
        let report = run(&BenchConfig::default()).expect("benchmark runs");
        println!("{}", serde_json::to_string(&report).unwrap_or_default());
    }
}
