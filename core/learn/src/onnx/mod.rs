//! ONNX export of an [`InferencePolicy`], so that other runtimes (ONNX Runtime, TensorRT, a
//! robot's own C++ stack) run our policies: one graph from raw actor observations to actions,
//! the observation normalizer and the action head folded in, weights as initializers, and
//! whatever a runtime needs to feed it as named metadata.
//!
//! The graph (opset [`OPSET`], IR version [`IR_VERSION`]), for an input `obs` of shape
//! `[batch, observations]` and an output `actions` of shape `[batch, actions]`:
//!
//! - normalizer (when the run had one): `Clip(Div(Sub(obs, mean), √(var + 1e-8)), −clip, clip)`;
//! - every layer: `Gemm(x, W, b, transB = 1)` (W row-major `out × in`, as stored), the hidden
//!   activation after every hidden layer (`Elu` with α = 1, `Relu`, `Tanh`; none for identity);
//! - squashed head: `y = Tanh(z)`, `a = P·Relu(y) + N·Relu(−y) + O` per action, which is
//!   [`squash_to_action`] written with standard operators (for a range holding 0:
//!   `P = high`, `N = low`, `O = 0`; otherwise `P = −N = ½(high − low)`, `O = ½(low + high)`).
//!   A linear head (PPO's mean) adds nothing.
//!
//! Metadata (`metadata_props`): the keys of [`policy_metadata`] and whatever the caller adds
//! (core adds the robot's joint order, gains, default pose and action scale).

pub mod proto;

use std::path::Path;

use prost::Message;

use crate::activation::Activation;
use crate::error::LearnError;
use crate::inference::{ActionHead, InferencePolicy, squash_to_action};
use proto::{
    AttributeProto, Dimension, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, StringStringEntryProto,
    TensorProto, TensorShapeProto, TensorTypeProto, TypeProto, ValueInfoProto, attribute_type,
};

/// The ONNX operator-set version the graph is written against.
pub const OPSET: i64 = 17;
/// The ONNX IR version of opset 17.
pub const IR_VERSION: i64 = 8;
/// Name of the graph input (raw actor observations).
pub const INPUT: &str = "obs";
/// Name of the graph output (env actions).
pub const OUTPUT: &str = "actions";
/// The normalizer's variance epsilon ([`crate::normalizer::Normalizer::apply`]).
const NORMALIZER_EPS: f64 = 1e-8;

/// The metadata an exported policy carries about itself: `physhsi.observation_layout` (JSON
/// `[{"name", "len"}, …]` of the actor input, in order), `physhsi.action_head` (`linear` or
/// `squashed`), `physhsi.iteration`, `physhsi.env_steps`, `physhsi.learner_config` (the
/// learner's TOML the policy file carries).
pub fn policy_metadata(policy: &InferencePolicy) -> Vec<(String, String)> {
    let head = match policy.head {
        ActionHead::Linear => "linear",
        ActionHead::Squashed { .. } => "squashed",
    };
    vec![
        (
            "physhsi.observation_layout".into(),
            serde_json::to_string(&policy.spec.actor_obs.slices).unwrap_or_default(),
        ),
        ("physhsi.action_head".into(), head.into()),
        ("physhsi.iteration".into(), policy.iteration.to_string()),
        ("physhsi.env_steps".into(), policy.env_steps.to_string()),
        ("physhsi.learner_config".into(), policy.config.clone()),
    ]
}

/// Builds nodes and initializers with unique value names.
#[derive(Default)]
struct GraphBuilder {
    nodes: Vec<NodeProto>,
    initializers: Vec<TensorProto>,
}

impl GraphBuilder {
    /// A constant float tensor named `name`.
    fn constant(&mut self, name: &str, dims: &[usize], values: &[f32]) -> String {
        let raw_data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.initializers.push(TensorProto {
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: proto::FLOAT,
            name: name.into(),
            raw_data,
        });
        name.into()
    }

    /// Applies `op` to `inputs`; returns the output's name.
    fn node(&mut self, op: &str, inputs: &[&str], attribute: Vec<AttributeProto>) -> String {
        let output = format!("{}_{}", op.to_lowercase(), self.nodes.len());
        self.nodes.push(NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![output.clone()],
            name: output.clone(),
            op_type: op.into(),
            attribute,
        });
        output
    }

    /// Renames the last node's output (the graph output's name; an MLP has at least one
    /// layer, so there is a last node).
    fn rename_last_output(&mut self, name: &str) {
        if let Some(node) = self.nodes.last_mut() {
            node.output = vec![name.into()];
        }
    }
}

fn int_attribute(name: &str, i: i64) -> AttributeProto {
    AttributeProto { name: name.into(), r#type: attribute_type::INT, i, ..Default::default() }
}

fn float_attribute(name: &str, f: f32) -> AttributeProto {
    AttributeProto { name: name.into(), r#type: attribute_type::FLOAT, f, ..Default::default() }
}

fn tensor_value(name: &str, width: usize, doc: &str) -> ValueInfoProto {
    let dim = vec![
        Dimension { dim_value: None, dim_param: Some("batch".into()) },
        Dimension { dim_value: Some(width as i64), dim_param: None },
    ];
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto {
                elem_type: proto::FLOAT,
                shape: Some(TensorShapeProto { dim }),
            }),
        }),
        doc_string: doc.into(),
    }
}

/// The per-action `(P, N, O)` of the squashed head written as `P·Relu(y) + N·Relu(−y) + O`.
fn squash_coefficients(low: &[f32], high: &[f32]) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let mut p = Vec::with_capacity(low.len());
    let mut n = Vec::with_capacity(low.len());
    let mut o = Vec::with_capacity(low.len());
    for (&lo, &hi) in low.iter().zip(high) {
        // Read back off the mapping itself, so the two cannot drift apart.
        let centre = squash_to_action(0.0, lo, hi);
        p.push(squash_to_action(1.0, lo, hi) - centre);
        n.push(squash_to_action(-1.0, lo, hi) - centre);
        o.push(centre);
    }
    (p, n, o)
}

/// The ONNX model of `policy`, with `extra` metadata after [`policy_metadata`].
pub fn policy_model(policy: &InferencePolicy, extra: &[(String, String)]) -> ModelProto {
    let mut g = GraphBuilder::default();
    let spec = policy.actor.spec();
    let mut x = INPUT.to_string();
    if let Some(n) = &policy.normalizer {
        let mean: Vec<f32> = n.mean.iter().map(|&m| m as f32).collect();
        let std: Vec<f32> = n.var.iter().map(|&v| (v + NORMALIZER_EPS).sqrt() as f32).collect();
        let mean = g.constant("normalizer_mean", &[mean.len()], &mean);
        let std = g.constant("normalizer_std", &[std.len()], &std);
        let lo = g.constant("normalizer_clip_low", &[], &[-n.clip]);
        let hi = g.constant("normalizer_clip_high", &[], &[n.clip]);
        let centred = g.node("Sub", &[&x, &mean], vec![]);
        let scaled = g.node("Div", &[&centred, &std], vec![]);
        x = g.node("Clip", &[&scaled, &lo, &hi], vec![]);
    }
    let layers = policy.actor.layer_params();
    let last = layers.len() - 1;
    for (i, (inputs, outputs, w, b)) in layers.into_iter().enumerate() {
        let w = g.constant(&format!("layer{i}_weight"), &[outputs, inputs], w);
        let b = g.constant(&format!("layer{i}_bias"), &[outputs], b);
        x = g.node("Gemm", &[&x, &w, &b], vec![int_attribute("transB", 1)]);
        if i < last {
            x = match spec.activation {
                Activation::Elu => g.node("Elu", &[&x], vec![float_attribute("alpha", 1.0)]),
                Activation::Relu => g.node("Relu", &[&x], vec![]),
                Activation::Tanh => g.node("Tanh", &[&x], vec![]),
                Activation::Identity => x,
            };
        }
    }
    if let ActionHead::Squashed { low, high } = &policy.head {
        let (p, n, o) = squash_coefficients(low, high);
        let p = g.constant("head_positive", &[p.len()], &p);
        let n = g.constant("head_negative", &[n.len()], &n);
        let o = g.constant("head_offset", &[o.len()], &o);
        let y = g.node("Tanh", &[&x], vec![]);
        let up = g.node("Relu", &[&y], vec![]);
        let minus_y = g.node("Neg", &[&y], vec![]);
        let down = g.node("Relu", &[&minus_y], vec![]);
        let up = g.node("Mul", &[&up, &p], vec![]);
        let down = g.node("Mul", &[&down, &n], vec![]);
        let sum = g.node("Add", &[&up, &down], vec![]);
        g.node("Add", &[&sum, &o], vec![]);
    }
    g.rename_last_output(OUTPUT);
    let graph = GraphProto {
        node: g.nodes,
        name: "physhsi_policy".into(),
        initializer: g.initializers,
        doc_string: "raw actor observations → env actions".into(),
        input: vec![tensor_value(
            INPUT,
            spec.input,
            "actor observations, unnormalized, in physhsi.observation_layout",
        )],
        output: vec![tensor_value(
            OUTPUT,
            spec.output,
            "actions: PD targets are default_pose + action_scale · action",
        )],
    };
    let metadata_props = policy_metadata(policy)
        .into_iter()
        .chain(extra.iter().cloned())
        .map(|(key, value)| StringStringEntryProto { key, value })
        .collect();
    ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto { domain: String::new(), version: OPSET }],
        producer_name: "physhsi".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        domain: "org.physhsi".into(),
        model_version: 1,
        doc_string: format!(
            "physhsi policy: {} observations → {:?} → {} actions, trained {} iterations / {} env steps",
            spec.input, spec.hidden, spec.output, policy.iteration, policy.env_steps
        ),
        graph: Some(graph),
        metadata_props,
    }
}

/// Writes the ONNX model of `policy` (with `extra` metadata) to `path` atomically.
pub fn write_onnx(
    policy: &InferencePolicy,
    extra: &[(String, String)],
    path: &Path,
) -> Result<(), LearnError> {
    let bytes = policy_model(policy, extra).encode_to_vec();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| LearnError::io(dir, e))?;
    }
    physhsi_files::write_atomic(path, &bytes)
        .map_err(|e| LearnError::Checkpoint { path: path.to_path_buf(), message: e.message })
}

#[cfg(test)]
mod tests;
