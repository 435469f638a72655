#!/usr/bin/python3
"""Seed corpora of the libFuzzer targets (tests/fuzz/): small valid inputs the fuzzers mutate.

Run with Debian's interpreter (python3-numpy, python3-onnx):
    /usr/bin/python3 tests/fuzz/make_seeds.py tests/fuzz/corpus

corpus/amlp: AEROMLP v1 files (format in include/aeromanip/policy/mlp_format.hpp) of tiny 2-3-1
and 2-4-2 networks, with and without normalisation, action scaling and goldens, float32 and
float64, every activation; plus one with a corrupted checksum and one truncated. The 2-3-1 ELU
float32 file matches the fixed policy type the loader target loads into, so its goldens are
computed here in float64 (tolerance 1e-4 covers the float32 evaluation).
corpus/onnx: the graph shapes the importer accepts (examples/policy_tools/onnx_import.hpp):
Gemm (transB) + Elu, a Sub/Div/Clip normaliser with Constant nodes and MatMul + Add + Relu with a
final Clip(-1, 1), float64 initialisers with a Mul normaliser and Tanh.
"""
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

ACT = {"identity": 0, "relu": 1, "elu": 2, "tanh": 3}


def act_fn(name, x):
    if name == "elu":
        return np.where(x > 0, x, np.expm1(np.minimum(x, 0)))
    if name == "relu":
        return np.maximum(x, 0)
    if name == "tanh":
        return np.tanh(x)
    return x


def amlp(sizes, act, f64, norm, scaling, n_golden, rng):
    ws = [rng.normal(0, 0.7, (sizes[i + 1], sizes[i])) for i in range(len(sizes) - 1)]
    bs = [rng.normal(0, 0.2, sizes[i + 1]) for i in range(len(sizes) - 1)]
    dt = "<f8" if f64 else "<f4"
    ws = [w.astype(dt).astype(np.float64) for w in ws]
    bs = [b.astype(dt).astype(np.float64) for b in bs]
    mean = rng.normal(0, 0.5, sizes[0])
    var = rng.uniform(0.1, 2.0, sizes[0])
    eps, clip = 1e-5, 5.0
    goldens = []
    for _ in range(n_golden):
        x = rng.normal(0, 1.5, sizes[0])
        h = np.clip((x - mean) / np.sqrt(var + eps), -clip, clip) if norm else x
        for i, (w, b) in enumerate(zip(ws, bs)):
            h = w @ h + b
            if i + 1 < len(ws):
                h = act_fn(act, h)
        goldens.append((x, h))
    b = bytearray(b"AEROMLP\0")
    b += struct.pack("<IIII", 1, 2 if f64 else 1, ACT[act], len(sizes))
    b += struct.pack("<%dI" % len(sizes), *sizes)
    b += struct.pack("<II", (1 if norm else 0) | (2 if scaling else 0), n_golden)
    b += struct.pack("<dd", eps, clip)
    if norm:
        b += mean.astype("<f8").tobytes() + var.astype("<f8").tobytes()
    if scaling:
        low = -np.linspace(1.0, 2.0, sizes[-1])
        b += low.astype("<f8").tobytes() + (-low).astype("<f8").tobytes()
    b += struct.pack("<d", 1e-4)
    for w, bias in zip(ws, bs):
        b += w.astype(dt).tobytes() + bias.astype(dt).tobytes()
    for x, mu in goldens:
        b += x.astype("<f8").tobytes() + mu.astype("<f8").tobytes()
    b += struct.pack("<I", zlib.crc32(bytes(b)) & 0xFFFFFFFF)
    return bytes(b)


def onnx_model(nodes, inits, n_in, n_out, name):
    g = helper.make_graph(nodes, name, [helper.make_tensor_value_info("x", TensorProto.FLOAT,
                                                                       [1, n_in])],
                          [helper.make_tensor_value_info("y", TensorProto.FLOAT, [1, n_out])],
                          initializer=inits)
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 13)])
    return m.SerializeToString()


def main(out):
    out = Path(out)
    (out / "amlp").mkdir(parents=True, exist_ok=True)
    (out / "onnx").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20261215)
    files = {
        "tiny_elu_f32.amlp": amlp([2, 3, 1], "elu", False, True, True, 2, rng),
        "tiny_relu_f64.amlp": amlp([2, 3, 1], "relu", True, False, False, 1, rng),
        "tiny_tanh_f32.amlp": amlp([2, 4, 2], "tanh", False, True, False, 0, rng),
        "tiny_identity_f64.amlp": amlp([2, 2], "identity", True, False, True, 1, rng),
    }
    good = files["tiny_elu_f32.amlp"]
    bad = bytearray(good)
    bad[60] ^= 0x10
    files["tiny_bad_crc.amlp"] = bytes(bad)
    files["tiny_truncated.amlp"] = good[:-9]
    for k, v in files.items():
        (out / "amlp" / k).write_bytes(v)

    f32 = lambda a: np.asarray(a, dtype=np.float32)
    w1, b1 = f32(rng.normal(0, 0.5, (3, 2))), f32(rng.normal(0, 0.1, 3))
    w2, b2 = f32(rng.normal(0, 0.5, (1, 3))), f32(rng.normal(0, 0.1, 1))
    # Gemm(transB = 1) + Elu, raw_data initialisers (what torch.onnx writes).
    m1 = onnx_model([
        helper.make_node("Gemm", ["x", "W1", "B1"], ["h1"], transB=1),
        helper.make_node("Elu", ["h1"], ["a1"], alpha=1.0),
        helper.make_node("Gemm", ["a1", "W2", "B2"], ["y"], transB=1),
    ], [numpy_helper.from_array(w1, "W1"), numpy_helper.from_array(b1, "B1"),
        numpy_helper.from_array(w2, "W2"), numpy_helper.from_array(b2, "B2")], 2, 1, "gemm_elu")
    # Normaliser from Constant nodes, MatMul + Add + Relu, final Clip(-1, 1); typed float fields.
    const = lambda name, arr: helper.make_node(
        "Constant", [], [name], value=helper.make_tensor(name + "_t", TensorProto.FLOAT,
                                                         list(np.shape(arr)),
                                                         np.ravel(arr).tolist()))
    m2 = onnx_model([
        const("mean", f32([0.1, -0.2])), const("den", f32([1.5, 0.7])),
        const("lo", f32(-5.0)), const("hi", f32(5.0)),
        const("one_lo", f32(-1.0)), const("one_hi", f32(1.0)),
        const("M1", w1.T.copy()), const("A1", b1), const("M2", w2.T.copy()), const("A2", b2),
        helper.make_node("Sub", ["x", "mean"], ["s"]),
        helper.make_node("Div", ["s", "den"], ["d"]),
        helper.make_node("Clip", ["d", "lo", "hi"], ["c"]),
        helper.make_node("MatMul", ["c", "M1"], ["m1"]),
        helper.make_node("Add", ["m1", "A1"], ["h1"]),
        helper.make_node("Relu", ["h1"], ["a1"]),
        helper.make_node("MatMul", ["a1", "M2"], ["m2"]),
        helper.make_node("Add", ["m2", "A2"], ["h2"]),
        helper.make_node("Clip", ["h2", "one_lo", "one_hi"], ["y"]),
    ], [], 2, 1, "norm_matmul_relu")
    # float64 initialisers, Mul normaliser, Tanh.
    f64 = lambda a: np.asarray(a, dtype=np.float64)
    m3 = onnx_model([
        helper.make_node("Mul", ["x", "inv"], ["n"]),
        helper.make_node("Gemm", ["n", "W1", "B1"], ["h1"], transB=1),
        helper.make_node("Tanh", ["h1"], ["a1"]),
        helper.make_node("Gemm", ["a1", "W2", "B2"], ["y"], transB=1),
    ], [numpy_helper.from_array(f64([0.5, 2.0]), "inv"),
        numpy_helper.from_array(f64(w1), "W1"), numpy_helper.from_array(f64(b1), "B1"),
        numpy_helper.from_array(f64(w2), "W2"), numpy_helper.from_array(f64(b2), "B2")], 2, 1,
        "double_tanh")
    for name, m in (("gemm_elu.onnx", m1), ("norm_matmul_relu.onnx", m2),
                    ("double_tanh.onnx", m3)):
        (out / "onnx" / name).write_bytes(m)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/fuzz/corpus")
