#!/usr/bin/python3
"""Independent check of a model written by `policy_tools export-onnx` (run with Debian's
/usr/bin/python3, python3-onnx and python3-numpy):

    check_onnx.py MODEL.onnx IO.csv

1. onnx.checker.check_model (full check, shape inference included);
2. the graph is evaluated node by node in float64 with numpy (the operators the exporter writes:
   Sub, Div, Clip, Gemm, Elu, Relu, Tanh), on the inputs of IO.csv (one row: the observation,
   then the expected action, as `--io-csv` writes them), and compared with the expected actions.
The expected actions are the AEROMLP file's network evaluated in double by policy_tools; the
model stores the same weights (float32 values are exact in float64), only the normaliser's
denominator is rounded once to the tensor type, so the difference is about one float32 rounding
of the normalised input times the network's gain: 1e-5 is the limit (as policy_tools').
Exit status 0 when both checks pass.
"""
import sys

import numpy as np
import onnx
from onnx import numpy_helper


def evaluate(model, x):
    g = model.graph
    env = {t.name: numpy_helper.to_array(t).astype(np.float64) for t in g.initializer}
    env[g.input[0].name] = x
    for n in g.node:
        a = [env[i] for i in n.input]
        attrs = {at.name: onnx.helper.get_attribute_value(at) for at in n.attribute}
        if n.op_type == "Sub":
            y = a[0] - a[1]
        elif n.op_type == "Div":
            y = a[0] / a[1]
        elif n.op_type == "Clip":
            y = np.clip(a[0], a[1], a[2])
        elif n.op_type == "Gemm":
            w = a[1].T if attrs.get("transB", 0) else a[1]
            y = attrs.get("alpha", 1.0) * (a[0] @ w) + attrs.get("beta", 1.0) * a[2]
        elif n.op_type == "Elu":
            al = attrs.get("alpha", 1.0)
            y = np.where(a[0] > 0, a[0], al * np.expm1(np.minimum(a[0], 0)))
        elif n.op_type == "Relu":
            y = np.maximum(a[0], 0)
        elif n.op_type == "Tanh":
            y = np.tanh(a[0])
        else:
            raise SystemExit(f"unexpected operator {n.op_type}")
        env[n.output[0]] = y
    return env[g.output[0].name]


def main():
    model = onnx.load(sys.argv[1])
    onnx.checker.check_model(model, full_check=True)
    io = np.loadtxt(sys.argv[2], delimiter=",", ndmin=2)
    n_in = model.graph.input[0].type.tensor_type.shape.dim[1].dim_value
    x, expected = io[:, :n_in], io[:, n_in:]
    got = evaluate(model, x)
    err = float(np.max(np.abs(got - expected)))
    print(f"{sys.argv[1]}: checker passed; {len(x)} inputs, largest action difference {err:.3g}")
    if not err <= 1e-5:
        raise SystemExit("the ONNX model does not reproduce the actions")


if __name__ == "__main__":
    main()
