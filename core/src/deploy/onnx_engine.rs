//! An ONNX policy run by tract (pure Rust, `onnx-engine` feature), through a
//! [`ForeignLayout`]: the runtime's actor input in, our action out.

use super::foreign::{ForeignLayout, ForeignPolicyMap};
use super::runtime::Actor;
use std::path::Path;
use std::sync::Arc;
use tract_onnx::prelude::*;

/// An ONNX model with its layout, ready to act on one actor input at a time.
pub struct OnnxActor {
    plan: Arc<TypedRunnableModel>,
    layout: ForeignLayout,
}

impl std::fmt::Debug for OnnxActor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxActor").field("layout", &self.layout).finish_non_exhaustive()
    }
}

/// Checks that the model's `which` (input or output) named by the map is where it is expected.
fn check_name(which: &str, want: Option<&str>, have: &str, model: &Path) -> anyhow::Result<()> {
    match want {
        Some(w) if w != have => {
            anyhow::bail!("{}: the map names {which} {w:?}, the model's {which} is {have:?}", model.display())
        }
        _ => Ok(()),
    }
}

impl OnnxActor {
    /// Loads `map.model` for a batch of one with the input width `layout` gives, optimizes it
    /// and checks its input and output names and widths against the map.
    pub fn load(map: &ForeignPolicyMap, layout: ForeignLayout) -> anyhow::Result<Self> {
        let path = &map.model;
        let err = |e: TractError| anyhow::anyhow!("{}: {e:#}", path.display());
        let mut model = tract_onnx::onnx().model_for_path(path).map_err(err)?;
        let inputs = model.input_outlets().map_err(err)?.to_vec();
        let outputs = model.output_outlets().map_err(err)?.to_vec();
        anyhow::ensure!(
            inputs.len() == 1 && outputs.len() == 1,
            "{}: the model has {} inputs and {} outputs: expected one of each",
            path.display(),
            inputs.len(),
            outputs.len()
        );
        check_name("input", map.input.as_deref(), &model.node(inputs[0].node).name, path)?;
        let output_name =
            model.outlet_label(outputs[0]).unwrap_or(&model.node(outputs[0].node).name).to_string();
        check_name("output", map.output.as_deref(), &output_name, path)?;
        model = model.with_input_fact(0, f32::fact([1, layout.input_width()]).into()).map_err(err)?;
        let typed = model.into_optimized().map_err(err)?;
        let width = typed.output_fact(0).map_err(err)?.shape.as_concrete().map(|s| s.to_vec());
        anyhow::ensure!(
            width.as_deref() == Some(&[1, layout.output_width()][..]),
            "{}: for an input of {} values the model gives an output of shape {width:?}: the map's action.joints lists {}",
            path.display(),
            layout.input_width(),
            layout.output_width()
        );
        let plan = typed.into_runnable().map_err(err)?;
        Ok(Self { plan, layout })
    }

    /// Loads the map file at `path` and its model for a policy input `schema`, with the task's
    /// joint names, default pose and action scale.
    pub fn from_map_file(
        path: &Path,
        schema: &crate::task::ObsSchema,
        joint_names: &[String],
        our_default: crate::task::JointVec,
        our_scale: f32,
    ) -> anyhow::Result<Self> {
        let map = ForeignPolicyMap::read(path)?;
        let layout = ForeignLayout::resolve(&map, path, schema, joint_names, our_default, our_scale)?;
        Self::load(&map, layout)
    }
}

impl Actor for OnnxActor {
    fn act(&mut self, obs: &[f32]) -> anyhow::Result<Vec<f32>> {
        let x = self.layout.model_input(obs);
        let input = Tensor::from_shape(&[1, x.len()], &x)?;
        let out = self.plan.run(tvec!(input.into()))?;
        let y = out[0].to_plain_array_view::<f32>()?;
        let y: Vec<f32> = y.iter().copied().collect();
        Ok(self.layout.our_action(&y))
    }
}
