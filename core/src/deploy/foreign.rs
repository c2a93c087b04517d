//! Policies trained elsewhere (IsaacLab, mjlab, a TorchScript model exported to ONNX): a small
//! TOML file says how physhsi's actor input becomes the model's input and how the model's output
//! becomes physhsi's action, so the deploy runtime and the rehearsals run it unchanged.
//!
//! ```toml
//! model = "policy.onnx"          # relative to this file
//! input = "obs"                  # graph input and output names (default: the first of each)
//! output = "actions"
//!
//! [observation]                  # the model's input, in order: either the whole actor input
//! same = true                    # as physhsi builds it, or a list of parts:
//! # parts = [{ slice = "history[t-1].ang_vel", scale = 0.25 }, { zeros = 3 }, …]
//!
//! [action]                       # the model's outputs, in order, by URDF joint name (default:
//! joints = ["left_hip_pitch_joint", …]   # physhsi's order); joints it leaves out hold the
//! scale = 0.25                   # default pose. Target = default_pose + scale · output, per
//! default_pose = [0.0, …]        # joint in `joints` order (defaults: 0.25, physhsi's pose).
//! ```
//!
//! A PD target `q = d' + s'·y` of the model's joint is physhsi's action
//! `a = (d' + s'·y − d) / s` for its default pose `d` and action scale `s` ([`ForeignLayout`]).

use crate::task::{JointVec, NUM_JOINTS, ObsSchema};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One part of the model's input: a slice of ours, or zeros.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum InputPart {
    /// A named slice of physhsi's actor input.
    Slice(SlicePart),
    /// Inputs physhsi does not have.
    Zeros(ZerosPart),
}

/// `{ slice = "…", scale = … }`: a named slice of physhsi's actor input, times `scale`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlicePart {
    /// The slice's name in the policy's observation layout (`physhsi policy info`).
    pub slice: String,
    /// Factor applied to every value (default 1).
    #[serde(default = "one")]
    pub scale: f32,
}

/// `{ zeros = n }`: `n` inputs fed as zeros.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZerosPart {
    /// How many.
    pub zeros: usize,
}

fn one() -> f32 {
    1.0
}

/// `[observation]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ObservationMap {
    /// The model's input is physhsi's actor input as it is.
    #[serde(default)]
    pub same: bool,
    /// Otherwise, the parts in the model's order.
    #[serde(default)]
    pub parts: Vec<InputPart>,
}

/// `[action]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ActionMap {
    /// The model's outputs by URDF joint name (default: physhsi's joint order).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Target offset per output unit (rad); default physhsi's action scale.
    #[serde(default)]
    pub scale: Option<f32>,
    /// The pose of a zero output per joint in `joints` order (rad); default physhsi's.
    #[serde(default)]
    pub default_pose: Option<Vec<f32>>,
}

/// The whole map file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForeignPolicyMap {
    /// The model file, relative to the map file.
    pub model: PathBuf,
    /// Graph input name (default: the first input).
    #[serde(default)]
    pub input: Option<String>,
    /// Graph output name (default: the first output).
    #[serde(default)]
    pub output: Option<String>,
    /// How physhsi's actor input becomes the model's.
    #[serde(default)]
    pub observation: ObservationMap,
    /// How the model's output becomes physhsi's action.
    #[serde(default)]
    pub action: ActionMap,
}

impl ForeignPolicyMap {
    /// Reads a map file; the model path comes back resolved against the file's folder.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("reading the ONNX policy map {}: {e}", path.display()))?;
        let mut map: Self = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if map.model.is_relative() {
            map.model = path.parent().unwrap_or(Path::new("")).join(&map.model);
        }
        Ok(map)
    }
}

/// Where each model input comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// physhsi's actor input value at this index, times the factor.
    Ours(usize, f32),
    /// Zero.
    Zero,
}

/// A [`ForeignPolicyMap`] resolved against a task's actor input and joint table.
#[derive(Debug, Clone, PartialEq)]
pub struct ForeignLayout {
    inputs: Vec<Source>,
    /// Per model output: our joint index.
    joints: Vec<usize>,
    /// The model's target offset per output unit.
    scale: f32,
    /// Per model output: the model's zero-output pose.
    default_pose: Vec<f32>,
    /// Our default pose and action scale.
    our_default: JointVec,
    our_scale: f32,
}

impl ForeignLayout {
    /// Resolves `map` (read from `origin`, named in errors) against our actor input `schema`,
    /// joint names, default pose and action scale.
    pub fn resolve(
        map: &ForeignPolicyMap,
        origin: &Path,
        schema: &ObsSchema,
        joint_names: &[String],
        our_default: JointVec,
        our_scale: f32,
    ) -> anyhow::Result<Self> {
        let file = origin.display();
        let obs = &map.observation;
        anyhow::ensure!(
            obs.same == obs.parts.is_empty(),
            "{file}: [observation] needs either `same = true` or a non-empty `parts` list, not {}",
            if obs.same { "both" } else { "neither" }
        );
        let inputs = if obs.same {
            (0..schema.dim()).map(|i| Source::Ours(i, 1.0)).collect()
        } else {
            let mut inputs = Vec::new();
            for (k, part) in obs.parts.iter().enumerate() {
                match part {
                    InputPart::Slice(SlicePart { slice, scale }) => {
                        let (start, len) = schema.find(slice).ok_or_else(|| {
                            anyhow::anyhow!(
                                "{file}: observation.parts[{k}].slice = {slice:?}: not in the policy's observation layout; expected one of {}",
                                schema.slices.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
                            )
                        })?;
                        anyhow::ensure!(
                            scale.is_finite(),
                            "{file}: observation.parts[{k}].scale = {scale}: expected a finite number"
                        );
                        inputs.extend((start..start + len).map(|i| Source::Ours(i, *scale)));
                    }
                    InputPart::Zeros(ZerosPart { zeros }) => {
                        inputs.extend(std::iter::repeat_n(Source::Zero, *zeros))
                    }
                }
            }
            inputs
        };
        let names: Vec<String> = map.action.joints.clone().unwrap_or_else(|| joint_names.to_vec());
        let mut joints = Vec::with_capacity(names.len());
        for (k, name) in names.iter().enumerate() {
            let j = joint_names.iter().position(|n| n == name).ok_or_else(|| {
                anyhow::anyhow!(
                    "{file}: action.joints[{k}] = {name:?}: not a joint of this robot ({})",
                    joint_names.join(", ")
                )
            })?;
            anyhow::ensure!(!joints.contains(&j), "{file}: action.joints[{k}] = {name:?}: listed twice");
            joints.push(j);
        }
        let scale = map.action.scale.unwrap_or(our_scale);
        crate::config::check_positive([("action.scale", scale)])
            .map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
        let default_pose = match &map.action.default_pose {
            Some(p) => {
                anyhow::ensure!(
                    p.len() == joints.len(),
                    "{file}: action.default_pose has {} values: expected one per joint of action.joints ({})",
                    p.len(),
                    joints.len()
                );
                p.clone()
            }
            None => joints.iter().map(|&j| our_default[j]).collect(),
        };
        Ok(Self { inputs, joints, scale, default_pose, our_default, our_scale })
    }

    /// The model's input width.
    pub fn input_width(&self) -> usize {
        self.inputs.len()
    }

    /// The model's output width.
    pub fn output_width(&self) -> usize {
        self.joints.len()
    }

    /// The model's input for our actor input `obs`.
    pub fn model_input(&self, obs: &[f32]) -> Vec<f32> {
        self.inputs
            .iter()
            .map(|s| match *s {
                Source::Ours(i, f) => obs[i] * f,
                Source::Zero => 0.0,
            })
            .collect()
    }

    /// Our action for the model's output `y`: every joint the model drives gets the action of
    /// the model's target, the rest 0 (the default pose).
    pub fn our_action(&self, y: &[f32]) -> Vec<f32> {
        let mut a = vec![0.0; NUM_JOINTS];
        for (k, &j) in self.joints.iter().enumerate() {
            let target = self.default_pose[k] + self.scale * y[k];
            a[j] = (target - self.our_default[j]) / self.our_scale;
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        (0..NUM_JOINTS).map(|j| format!("j{j}")).collect()
    }

    fn schema() -> ObsSchema {
        ObsSchema::new([("a", 2), ("b", 3)])
    }

    fn parse(text: &str) -> ForeignPolicyMap {
        toml::from_str(text).unwrap()
    }

    fn resolve(text: &str) -> anyhow::Result<ForeignLayout> {
        let default: JointVec = std::array::from_fn(|j| 0.01 * j as f32);
        ForeignLayout::resolve(&parse(text), Path::new("map.toml"), &schema(), &names(), default, 0.25)
    }

    #[test]
    fn parts_pick_scale_and_pad_our_input() {
        let l = resolve(
            r#"model = "m.onnx"
               [observation]
               parts = [{ slice = "b", scale = 2.0 }, { zeros = 2 }, { slice = "a" }]"#,
        )
        .unwrap();
        assert_eq!(l.input_width(), 7);
        assert_eq!(l.model_input(&[1.0, 2.0, 3.0, 4.0, 5.0]), vec![6.0, 8.0, 10.0, 0.0, 0.0, 1.0, 2.0]);
        let same = resolve("model = \"m.onnx\"\n[observation]\nsame = true").unwrap();
        assert_eq!(same.model_input(&[1.0, 2.0, 3.0, 4.0, 5.0]), vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn the_models_targets_become_our_actions() {
        // Two joints, in the model's order j3 then j1, scale 0.5, its own default pose.
        let l = resolve(
            r#"model = "m.onnx"
               [observation]
               same = true
               [action]
               joints = ["j3", "j1"]
               scale = 0.5
               default_pose = [0.2, -0.1]"#,
        )
        .unwrap();
        let a = l.our_action(&[1.0, 2.0]);
        // j3: target 0.2 + 0.5 = 0.7, ours (0.7 − 0.03) / 0.25 = 2.68.
        assert!((a[3] - 2.68).abs() < 1e-5, "{}", a[3]);
        // j1: target −0.1 + 1.0 = 0.9, ours (0.9 − 0.01) / 0.25 = 3.56.
        assert!((a[1] - 3.56).abs() < 1e-5, "{}", a[1]);
        // The joints it does not drive hold the default pose.
        assert_eq!(
            a.iter().enumerate().filter(|(j, _)| ![1, 3].contains(j)).map(|(_, v)| *v).sum::<f32>(),
            0.0
        );
        // Without an [action] table the output is our action.
        let same = resolve("model = \"m.onnx\"\n[observation]\nsame = true").unwrap();
        let y: Vec<f32> = (0..NUM_JOINTS).map(|j| j as f32 * 0.1).collect();
        let a = same.our_action(&y);
        assert!(a.iter().zip(&y).all(|(a, y)| (a - y).abs() < 1e-5));
    }

    #[test]
    fn bad_maps_are_named_with_the_file_field_and_value() {
        let cases = [
            ("model = \"m.onnx\"", "needs either `same = true` or a non-empty `parts` list"),
            (
                "model = \"m.onnx\"\n[observation]\nparts = [{ slice = \"c\" }]",
                "map.toml: observation.parts[0].slice = \"c\": not in the policy's observation layout; expected one of a, b",
            ),
            (
                "model = \"m.onnx\"\n[observation]\nsame = true\n[action]\njoints = [\"j1\", \"knee\"]",
                "action.joints[1] = \"knee\": not a joint of this robot",
            ),
            (
                "model = \"m.onnx\"\n[observation]\nsame = true\n[action]\njoints = [\"j1\", \"j1\"]",
                "action.joints[1] = \"j1\": listed twice",
            ),
            (
                "model = \"m.onnx\"\n[observation]\nsame = true\n[action]\nscale = 0.0",
                "action.scale = 0: expected a finite number > 0",
            ),
            (
                "model = \"m.onnx\"\n[observation]\nsame = true\n[action]\njoints = [\"j1\"]\ndefault_pose = [0.0, 1.0]",
                "action.default_pose has 2 values: expected one per joint of action.joints (1)",
            ),
        ];
        for (text, want) in cases {
            let e = resolve(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text}\n→ {e}");
        }
    }

    #[test]
    fn a_map_file_resolves_its_model_next_to_itself_and_names_itself_on_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.toml");
        std::fs::write(&path, "model = \"policy.onnx\"\n[observation]\nsame = true\n").unwrap();
        assert_eq!(ForeignPolicyMap::read(&path).unwrap().model, dir.path().join("policy.onnx"));
        std::fs::write(&path, "model = \"policy.onnx\"\nmodle = 1\n").unwrap();
        let e = ForeignPolicyMap::read(&path).unwrap_err().to_string();
        assert!(e.contains("map.toml") && e.contains("modle"), "{e}");
    }
}
