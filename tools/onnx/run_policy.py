#!/usr/bin/env python3
"""Runs an exported physhsi policy with ONNX Runtime, for the ONNX parity test.

Usage: run_policy.py MODEL.onnx OBS.f32 ROWS COLS OUT.f32

The model first passes the `onnx` package's checker (full check, with shape inference).
OBS.f32 holds ROWS x COLS little-endian float32 observations (row-major). The actions ONNX
Runtime computes are written to OUT.f32 the same way; the model's input/output names, shapes
and metadata are printed as one JSON object on stdout.
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort


def main() -> int:
    if len(sys.argv) != 6:
        print(__doc__, file=sys.stderr)
        return 2
    model, obs_path, rows, cols, out_path = sys.argv[1:]
    onnx.checker.check_model(onnx.load(model), full_check=True)
    obs = np.fromfile(obs_path, dtype="<f4").reshape(int(rows), int(cols))
    session = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
    inputs = session.get_inputs()
    outputs = session.get_outputs()
    actions = session.run([outputs[0].name], {inputs[0].name: obs})[0]
    actions.astype("<f4").tofile(out_path)
    meta = session.get_modelmeta()
    print(json.dumps({
        "onnxruntime": ort.__version__,
        "checker": "onnx " + onnx.__version__,
        "input": {"name": inputs[0].name, "shape": [str(d) for d in inputs[0].shape]},
        "output": {"name": outputs[0].name, "shape": [str(d) for d in outputs[0].shape]},
        "producer": meta.producer_name,
        "metadata": meta.custom_metadata_map,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
