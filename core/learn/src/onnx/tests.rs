//! The exported file decodes back to the model built, and evaluating its graph operator by
//! operator — a small reference interpreter of the ONNX semantics of the nine operators used —
//! gives our own inference's actions. ONNX Runtime runs the same files in the cross-crate test
//! `tests/tests/onnx_export.rs`.

use super::*;
use crate::env::{EnvSpec, ObsSchema};
use crate::linalg::Matrix;
use crate::mlp::{Mlp, MlpSpec};
use crate::normalizer::Normalizer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

fn policy(activation: Activation, head: ActionHead, normalized: bool, seed: u64) -> InferencePolicy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (inputs, actions) = (7, 3);
    let actor =
        Mlp::new(MlpSpec { input: inputs, hidden: vec![16, 8], output: actions, activation }, &mut rng);
    let normalizer = normalized.then(|| Normalizer {
        mean: (0..inputs).map(|_| rng.random_range(-2.0..2.0)).collect(),
        var: (0..inputs).map(|_| rng.random_range(0.01..4.0)).collect(),
        count: 100.0,
        clip: 1.5,
    });
    let schema = ObsSchema::new([("a", 4), ("b", 3)]);
    InferencePolicy {
        spec: EnvSpec {
            actor_obs: schema.clone(),
            critic_obs: schema,
            action_dim: actions,
            amp_obs: None,
            reward_terms: vec![],
            info_names: vec![],
            dt: 0.02,
            action_bounds: None,
        },
        config: "seed = 1\n".into(),
        actor,
        normalizer,
        head,
        iteration: 12,
        env_steps: 3456,
    }
}

/// A value of the interpreter: a shape and row-major floats.
#[derive(Clone, Debug)]
struct Value {
    dims: Vec<usize>,
    data: Vec<f32>,
}

/// Elementwise `f(a, b)`, `b` broadcast along the last axis when it is a vector or a scalar.
fn broadcast(a: &Value, b: &Value, f: impl Fn(f32, f32) -> f32) -> Value {
    let width = b.data.len();
    let data = a.data.iter().enumerate().map(|(i, &x)| f(x, b.data[i % width])).collect();
    Value { dims: a.dims.clone(), data }
}

fn map(a: &Value, f: impl Fn(f32) -> f32) -> Value {
    Value { dims: a.dims.clone(), data: a.data.iter().map(|&x| f(x)).collect() }
}

fn attribute(node: &NodeProto, name: &str) -> Option<AttributeProto> {
    node.attribute.iter().find(|a| a.name == name).cloned()
}

/// Evaluates `model` on `obs` by the ONNX operator definitions.
fn interpret(model: &ModelProto, obs: &Matrix) -> Matrix {
    let graph = model.graph.as_ref().expect("a graph");
    let mut values: HashMap<String, Value> = HashMap::new();
    for t in &graph.initializer {
        assert_eq!(t.data_type, proto::FLOAT);
        let data: Vec<f32> =
            t.raw_data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
        let dims: Vec<usize> = t.dims.iter().map(|&d| d as usize).collect();
        assert_eq!(data.len(), dims.iter().product::<usize>(), "{}: raw_data fits its dims", t.name);
        values.insert(t.name.clone(), Value { dims, data });
    }
    values.insert(
        graph.input[0].name.clone(),
        Value { dims: vec![obs.rows, obs.cols], data: obs.data.clone() },
    );
    for node in &graph.node {
        let arg = |i: usize| values[&node.input[i]].clone();
        let out = match node.op_type.as_str() {
            "Sub" => broadcast(&arg(0), &arg(1), |x, y| x - y),
            "Div" => broadcast(&arg(0), &arg(1), |x, y| x / y),
            "Mul" => broadcast(&arg(0), &arg(1), |x, y| x * y),
            "Add" => broadcast(&arg(0), &arg(1), |x, y| x + y),
            "Clip" => {
                let (lo, hi) = (arg(1).data[0], arg(2).data[0]);
                map(&arg(0), |x| x.clamp(lo, hi))
            }
            "Relu" => map(&arg(0), |x| x.max(0.0)),
            "Neg" => map(&arg(0), |x| -x),
            "Tanh" => map(&arg(0), f32::tanh),
            "Elu" => {
                let alpha = attribute(node, "alpha").map_or(1.0, |a| a.f);
                map(&arg(0), |x| if x > 0.0 { x } else { alpha * x.exp_m1() })
            }
            "Gemm" => {
                assert_eq!(attribute(node, "transB").map(|a| a.i), Some(1), "weights are stored out × in");
                let (x, w, b) = (arg(0), arg(1), arg(2));
                let (rows, inner, out) = (x.dims[0], x.dims[1], w.dims[0]);
                assert_eq!(w.dims[1], inner, "{}: inner widths", node.name);
                let mut data = vec![0.0; rows * out];
                for r in 0..rows {
                    for o in 0..out {
                        let dot: f64 = (0..inner)
                            .map(|k| x.data[r * inner + k] as f64 * w.data[o * inner + k] as f64)
                            .sum();
                        data[r * out + o] = (dot + b.data[o] as f64) as f32;
                    }
                }
                Value { dims: vec![rows, out], data }
            }
            other => panic!("the exporter wrote an operator the interpreter does not know: {other}"),
        };
        values.insert(node.output[0].clone(), out);
    }
    let out = &values[&graph.output[0].name];
    Matrix { rows: out.dims[0], cols: out.dims[1], data: out.data.clone() }
}

fn random_obs(rows: usize, cols: usize, seed: u64) -> Matrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Wide enough that the normalizer's clip is reached on some features.
    Matrix { rows, cols, data: (0..rows * cols).map(|_| rng.random_range(-6.0..6.0)).collect() }
}

fn max_abs_diff(a: &Matrix, b: &Matrix) -> f32 {
    assert_eq!((a.rows, a.cols), (b.rows, b.cols));
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn every_policy_kind_evaluates_to_our_actions() {
    let squashed = ActionHead::Squashed { low: vec![-2.0, 0.5, -3.0], high: vec![1.0, 2.5, 4.0] };
    let kinds = [
        (Activation::Elu, ActionHead::Linear, false),
        (Activation::Elu, ActionHead::Linear, true),
        (Activation::Relu, squashed.clone(), true),
        (Activation::Tanh, squashed, false),
        (Activation::Identity, ActionHead::Linear, true),
    ];
    for (seed, (activation, head, normalized)) in kinds.into_iter().enumerate() {
        let p = policy(activation, head, normalized, seed as u64);
        let obs = random_obs(64, 7, 100 + seed as u64);
        let ours = p.act(&obs).unwrap();
        let model = ModelProto::decode(policy_model(&p, &[]).encode_to_vec().as_slice()).unwrap();
        let theirs = interpret(&model, &obs);
        let diff = max_abs_diff(&ours, &theirs);
        assert!(diff <= 1e-5, "{activation:?} / normalized {normalized}: max |Δ| {diff}");
        // The outputs are not trivially equal: the actions vary across rows.
        assert!(ours.data.iter().any(|&a| (a - ours.data[0]).abs() > 1e-3));
    }
}

/// Sets the output layer's biases (the last parameters of the flat layout).
fn set_output_bias(p: &mut InferencePolicy, bias: &[f32]) {
    let n = p.actor.num_params();
    p.actor.params_mut()[n - bias.len()..].copy_from_slice(bias);
}

#[test]
fn the_squashed_head_reaches_both_bounds_and_the_clip_is_applied() {
    let low = vec![-2.0, 0.5, -3.0];
    let high = vec![1.0, 2.5, 4.0];
    let mut p =
        policy(Activation::Elu, ActionHead::Squashed { low: low.clone(), high: high.clone() }, true, 9);
    // Saturate the head with huge biases of both signs.
    set_output_bias(&mut p, &[50.0, -50.0, 50.0]);
    let out = interpret(&policy_model(&p, &[]), &random_obs(4, 7, 1));
    for row in out.data.chunks_exact(3) {
        let expected = [high[0], low[1], high[2]];
        assert!(row.iter().zip(expected).all(|(a, e)| (a - e).abs() < 1e-5), "{row:?} against {expected:?}");
    }
    // Inputs far beyond the clip act as inputs just past it.
    set_output_bias(&mut p, &[0.0; 3]);
    let n = p.normalizer.clone().unwrap();
    let far = Matrix { rows: 1, cols: 7, data: vec![1e6; 7] };
    let past_clip = Matrix {
        rows: 1,
        cols: 7,
        data: (0..7).map(|j| (n.mean[j] + 1.6 * (n.var[j] + 1e-8).sqrt()) as f32).collect(),
    };
    let model = policy_model(&p, &[]);
    assert!(max_abs_diff(&interpret(&model, &far), &interpret(&model, &past_clip)) < 1e-6);
    assert!(max_abs_diff(&interpret(&model, &far), &interpret(&model, &random_obs(1, 7, 5))) > 1e-3);
}

#[test]
fn the_file_round_trips_and_carries_its_metadata() {
    let p = policy(Activation::Elu, ActionHead::Linear, true, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/policy.onnx");
    let extra = vec![("physhsi.joint_names".to_string(), "[\"a\",\"b\",\"c\"]".to_string())];
    write_onnx(&p, &extra, &path).unwrap();
    let model = ModelProto::decode(std::fs::read(&path).unwrap().as_slice()).unwrap();
    assert_eq!(model, policy_model(&p, &extra));
    assert_eq!(model.ir_version, IR_VERSION);
    assert_eq!(model.opset_import[0].version, OPSET);
    let meta: HashMap<_, _> =
        model.metadata_props.iter().map(|e| (e.key.as_str(), e.value.as_str())).collect();
    assert_eq!(meta["physhsi.joint_names"], "[\"a\",\"b\",\"c\"]");
    assert_eq!(meta["physhsi.observation_layout"], r#"[{"name":"a","len":4},{"name":"b","len":3}]"#);
    assert_eq!(meta["physhsi.action_head"], "linear");
    assert_eq!(meta["physhsi.env_steps"], "3456");
    let graph = model.graph.unwrap();
    assert_eq!(graph.input[0].name, INPUT);
    assert_eq!(graph.output[0].name, OUTPUT);
    // Three layers: three Gemms, each with its weight stored exactly as our parameters.
    let gemms: Vec<_> = graph.node.iter().filter(|n| n.op_type == "Gemm").collect();
    assert_eq!(gemms.len(), 3);
    for (i, (inputs, outputs, w, _)) in p.actor.layer_params().into_iter().enumerate() {
        let t = graph.initializer.iter().find(|t| t.name == format!("layer{i}_weight")).unwrap();
        assert_eq!(t.dims, vec![outputs as i64, inputs as i64]);
        let stored: Vec<f32> =
            t.raw_data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(stored, w);
    }
}
