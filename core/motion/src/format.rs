//! The canonical clip file (`*.clip.npz`, format `physhsi-clip` version 1): a stored zip that
//! numpy opens with `np.load`, holding `clip.json` (the self-describing header: format, version,
//! fps, joint and body names, units, quaternion order, labels, key frames, object, provenance,
//! array list) and one `.npy` per array. Documented in `docs/motion_format.md`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::clip::{Clip, KeyFrame, ObjectKind, ObjectTrack, Provenance};
use crate::joints::check_joint_order;
use crate::npy::{read_npz, write_npz};
use crate::pt::{DType, PyValue, Tensor};

/// The `format` field of every canonical clip.
pub const FORMAT_NAME: &str = "physhsi-clip";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Largest accepted array entry when reading (512 MiB).
const MAX_ENTRY_BYTES: u64 = 512 << 20;

/// Units and conventions, written so a reader never has to guess.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conventions {
    /// Length unit.
    pub length: String,
    /// Angle unit.
    pub angle: String,
    /// Time unit.
    pub time: String,
    /// Quaternion component order.
    pub quaternion_order: String,
    /// World frame.
    pub world: String,
    /// Frame of `body_pos`.
    pub body_pos: String,
}

impl Default for Conventions {
    fn default() -> Self {
        Self {
            length: "m".into(),
            angle: "rad".into(),
            time: "s".into(),
            quaternion_order: "xyzw".into(),
            world: "z-up, gravity -z".into(),
            body_pos: "offset from the pelvis, world axes".into(),
        }
    }
}

/// The object part of the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectHeader {
    /// What the object is.
    pub kind: ObjectKind,
    /// Bounding-box size, if known.
    pub size: Option<[f32; 3]>,
    /// The synthesis rule that produced the track.
    pub rule: String,
}

/// `clip.json`: everything about a clip except its arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// Clip name.
    pub name: String,
    /// Frame rate (Hz).
    pub fps: f32,
    /// Number of frames.
    pub frames: usize,
    /// Joint names in array order.
    pub joint_names: Vec<String>,
    /// Body names of `body_pos`.
    pub body_names: Vec<String>,
    /// Units and conventions.
    pub conventions: Conventions,
    /// Skill label.
    pub skill: Option<String>,
    /// Stage label.
    pub stage: Option<String>,
    /// Key frames.
    pub key_frames: Vec<KeyFrame>,
    /// The object, if any (its arrays are `object_pos`, `object_quat`).
    pub object: Option<ObjectHeader>,
    /// Provenance.
    pub provenance: Provenance,
    /// `(name, shape)` of every array entry, in file order.
    pub arrays: Vec<(String, Vec<usize>)>,
    /// Kept source keys that are not tensors, as JSON.
    pub extra_values: Vec<(String, serde_json::Value)>,
    /// Kept source keys that are tensors: `(source key, array entry name)`.
    pub extra_arrays: Vec<(String, String)>,
}

/// Why a canonical clip could not be written, read or accepted.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// Reading or writing the container failed.
    #[error(transparent)]
    Npz(#[from] crate::npy::NpyError),
    /// The file is readable but not a valid canonical clip, or does not match expectations.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// What was expected.
        reason: String,
    },
}

/// What a loader requires of a clip.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Expect {
    /// Required joint names and order (e.g. from `joint_id.txt`); `None` accepts any.
    pub joint_names: Option<Vec<String>>,
    /// Required frame rate; `None` accepts any.
    pub fps: Option<f32>,
}

/// Writes a clip (validated first) atomically as a canonical `.clip.npz`.
pub fn write_clip(path: &Path, clip: &Clip) -> Result<(), FormatError> {
    let p = path.display().to_string();
    clip.validate().map_err(|e| FormatError::Invalid { path: p.clone(), reason: e.to_string() })?;
    let (t, j, b) = (clip.frames(), clip.num_joints(), clip.body_names.len());
    let f32_tensor = |shape: Vec<usize>, v: &[f32]| {
        Tensor::from_f32(shape, v)
            .map_err(|e| FormatError::Invalid { path: p.clone(), reason: e.to_string() })
    };
    let mut arrays = vec![
        ("root_pos".to_owned(), f32_tensor(vec![t, 3], &clip.root_pos)?),
        ("root_quat".to_owned(), f32_tensor(vec![t, 4], &clip.root_quat)?),
        ("base_height".to_owned(), f32_tensor(vec![t], &clip.base_height)?),
        ("joint_pos".to_owned(), f32_tensor(vec![t, j], &clip.joint_pos)?),
        ("joint_vel".to_owned(), f32_tensor(vec![t, j], &clip.joint_vel)?),
        ("body_pos".to_owned(), f32_tensor(vec![t, b, 3], &clip.body_pos)?),
    ];
    if let Some(o) = &clip.object {
        arrays.push(("object_pos".to_owned(), f32_tensor(vec![t, 3], &o.pos)?));
        arrays.push(("object_quat".to_owned(), f32_tensor(vec![t, 4], &o.quat)?));
    }
    let mut extra_values = Vec::new();
    let mut extra_arrays = Vec::new();
    for (i, (k, v)) in clip.extras.iter().enumerate() {
        match v {
            PyValue::Tensor(tensor) => {
                let entry = format!("extra_{i}");
                extra_arrays.push((k.clone(), entry.clone()));
                arrays.push((entry, tensor.clone()));
            }
            other => extra_values.push((k.clone(), other.to_json())),
        }
    }
    let header = Header {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        name: clip.name.clone(),
        fps: clip.fps,
        frames: t,
        joint_names: clip.joint_names.clone(),
        body_names: clip.body_names.clone(),
        conventions: Conventions::default(),
        skill: clip.skill.clone(),
        stage: clip.stage.clone(),
        key_frames: clip.key_frames.clone(),
        object: clip.object.as_ref().map(|o| ObjectHeader {
            kind: o.kind,
            size: o.size,
            rule: o.rule.clone(),
        }),
        provenance: clip.provenance.clone(),
        arrays: arrays.iter().map(|(n, t)| (n.clone(), t.shape().to_vec())).collect(),
        extra_values,
        extra_arrays,
    };
    let json = serde_json::to_vec_pretty(&header)
        .map_err(|e| FormatError::Invalid { path: p, reason: e.to_string() })?;
    write_npz(path, &arrays, &[("clip.json".to_owned(), json)])?;
    Ok(())
}

/// Reads a canonical clip and checks it against `expect` (joint names and order, fps).
pub fn read_clip(path: &Path, expect: &Expect) -> Result<Clip, FormatError> {
    let p = path.display().to_string();
    let invalid = |reason: String| FormatError::Invalid { path: p.clone(), reason };
    let npz = read_npz(path, MAX_ENTRY_BYTES)?;
    let json = npz
        .file("clip.json")
        .ok_or_else(|| invalid("no clip.json entry: not a physhsi canonical clip".into()))?;
    let h: Header = serde_json::from_slice(json).map_err(|e| invalid(format!("clip.json: {e}")))?;
    if h.format != FORMAT_NAME {
        return Err(invalid(format!("format {:?}, expected {FORMAT_NAME:?}", h.format)));
    }
    if h.version != FORMAT_VERSION {
        return Err(invalid(format!(
            "format version {}, this reader understands version {FORMAT_VERSION}",
            h.version
        )));
    }
    if let Some(names) = &expect.joint_names {
        check_joint_order(&h.joint_names, names).map_err(|e| invalid(format!("joint order: {e}")))?;
    }
    if let Some(fps) = expect.fps
        && (h.fps - fps).abs() > 1e-4 * fps
    {
        return Err(invalid(format!("fps {} Hz, expected {fps} Hz", h.fps)));
    }
    let array = |name: &str| -> Result<Vec<f32>, FormatError> {
        let t = npz.array(name).ok_or_else(|| invalid(format!("array {name} is missing")))?;
        if t.dtype() != DType::F32 {
            return Err(invalid(format!("array {name} has dtype {}, expected float32", t.dtype().name())));
        }
        Ok(t.as_f32_vec().unwrap_or_default())
    };
    let object = match &h.object {
        Some(o) => Some(ObjectTrack {
            kind: o.kind,
            pos: array("object_pos")?,
            quat: array("object_quat")?,
            size: o.size,
            rule: o.rule.clone(),
        }),
        None => None,
    };
    let mut extras: Vec<(String, PyValue)> = Vec::new();
    for (k, entry) in &h.extra_arrays {
        let t =
            npz.array(entry).ok_or_else(|| invalid(format!("extra array {entry} (key {k}) is missing")))?;
        extras.push((k.clone(), PyValue::Tensor(t.clone())));
    }
    extras.extend(h.extra_values.iter().map(|(k, v)| (k.clone(), py_from_json(v))));
    let clip = Clip {
        name: h.name,
        fps: h.fps,
        joint_names: h.joint_names,
        body_names: h.body_names,
        root_pos: array("root_pos")?,
        root_quat: array("root_quat")?,
        base_height: array("base_height")?,
        joint_pos: array("joint_pos")?,
        joint_vel: array("joint_vel")?,
        body_pos: array("body_pos")?,
        object,
        skill: h.skill,
        stage: h.stage,
        key_frames: h.key_frames,
        provenance: h.provenance,
        extras,
    };
    if clip.frames() != h.frames {
        return Err(invalid(format!("header says {} frames, base_height has {}", h.frames, clip.frames())));
    }
    clip.validate().map_err(|e| invalid(e.to_string()))?;
    Ok(clip)
}

/// The value a JSON extra stands for (lists for both lists and tuples).
fn py_from_json(v: &serde_json::Value) -> PyValue {
    use serde_json::Value as J;
    match v {
        J::Null => PyValue::None,
        J::Bool(b) => PyValue::Bool(*b),
        J::Number(n) => {
            n.as_i64().map_or_else(|| PyValue::Float(n.as_f64().unwrap_or(f64::NAN)), PyValue::Int)
        }
        J::String(s) => PyValue::Str(s.clone()),
        J::Array(a) => PyValue::List(a.iter().map(py_from_json).collect()),
        J::Object(m) => {
            PyValue::Dict(m.iter().map(|(k, v)| (PyValue::Str(k.clone()), py_from_json(v))).collect())
        }
    }
}
