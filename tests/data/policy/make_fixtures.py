#!/usr/bin/python3
"""Reference fixtures for the static MLP evaluator (include/aeromanip/policy/mlp.hpp).

Run with Debian's interpreter (python3-torch 1.13, python3-onnx, python3-numpy):
    /usr/bin/python3 tests/data/policy/make_fixtures.py tests/data/policy

Writes, from fixed seeds:
  small_f32.amlp, small_f64.amlp   33-64-64-10 ELU policy in our AEROMLP v1 format (float32 /
                                   float64 weights), with rl_games normalisation statistics,
                                   action scaling and 4 golden vectors each
  small_io_f32.bin, small_io_f64.bin  64 reference samples: raw observation, mu, action
  small_f32.onnx                   the same float32 policy (normaliser + actor) from torch.onnx
  paper_f32.amlp, paper_io_f32.bin the paper-size actor 33-512-256-128-10 (float32), 16 samples
The AEROMLP writer below is an independent implementation of the format documented in
include/aeromanip/policy/mlp_format.hpp (struct + zlib.crc32), so the C++ parser is checked
against it.

Reference semantics (rl_games RunningMeanStd + player, deterministic):
  x_n = clamp((x - mean.float()) / sqrt(var.float() + 1e-5), -5, 5); mu = actor(x_n)
  action = rescale_actions(low, high, clamp(mu, -1, 1)) = clamp(mu) * (high - low)/2 + (high + low)/2

io file layout (little-endian): u32 n, u32 in, u32 out, then per sample
  f64 obs[in], f64 mu[out], f64 action[out]
"""
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import torch
from torch import nn

EPS = 1e-5
CLIP = 5.0


def make_actor(sizes, gain_last):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(nn.ELU())
    net = nn.Sequential(*layers)
    with torch.no_grad():  # a wider output so that some actions saturate the [-1, 1] clamp
        net[-1].weight.mul_(gain_last)
        net[-1].bias.mul_(gain_last)
    return net


class NormalizedActor(nn.Module):
    """What runs at deployment: rl_games normalisation then the actor (mu)."""

    def __init__(self, actor, mean, var):
        super().__init__()
        self.actor = actor
        self.register_buffer("mean", mean)
        self.register_buffer("var", var)

    def forward(self, obs):
        x = (obs - self.mean) / torch.sqrt(self.var + EPS)
        return self.actor(torch.clamp(x, -CLIP, CLIP))


def statistics(n_in, gen):
    mean = torch.randn(n_in, generator=gen, dtype=torch.float64) * 0.5
    var = torch.rand(n_in, generator=gen, dtype=torch.float64) * 2.0 + 0.01
    var[5] = 0.0  # a constant observation element: eps keeps the division finite
    return mean, var


def observations(n, mean, var, gen):
    z = torch.randn(n, mean.numel(), generator=gen, dtype=torch.float64) * 2.5
    obs = mean + torch.sqrt(var + 0.01) * z  # some elements beyond +-5 sigma: clamp active
    obs[0] = mean  # normalises to exactly 0
    obs[1, :] = 1e3  # every element clamped
    return obs


def evaluate(actor, mean, var, obs, low, high, dtype):
    model = NormalizedActor(actor.to(dtype), mean.to(dtype), var.to(dtype)).to(dtype)
    with torch.no_grad():
        mu = model(obs.to(dtype))
        action = torch.clamp(mu, -1.0, 1.0) * (high.to(dtype) - low.to(dtype)) / 2.0 + (
            high.to(dtype) + low.to(dtype)) / 2.0
    return model, mu.double(), action.double()


def write_amlp(path, actor, sizes, dtype, mean, var, low, high, golden_obs, golden_mu, tol):
    b = bytearray(b"AEROMLP\0")
    code = 1 if dtype == torch.float32 else 2
    b += struct.pack("<IIII", 1, code, 2, len(sizes))  # version 1, dtype, ELU, n_sizes
    b += struct.pack("<%dI" % len(sizes), *sizes)
    b += struct.pack("<II", 3, golden_obs.shape[0])  # normalisation + action scaling
    b += struct.pack("<dd", EPS, CLIP)
    for v in (mean, var, low, high):
        b += np.asarray(v.numpy(), dtype="<f8").tobytes()
    b += struct.pack("<d", tol)
    np_dtype = "<f4" if dtype == torch.float32 else "<f8"
    for m in actor:
        if isinstance(m, nn.Linear):
            b += m.weight.detach().to(dtype).numpy().astype(np_dtype).tobytes()  # row-major
            b += m.bias.detach().to(dtype).numpy().astype(np_dtype).tobytes()
    for g in range(golden_obs.shape[0]):
        b += golden_obs[g].numpy().astype("<f8").tobytes()
        b += golden_mu[g].numpy().astype("<f8").tobytes()
    b += struct.pack("<I", zlib.crc32(bytes(b)) & 0xFFFFFFFF)
    Path(path).write_bytes(bytes(b))


def write_io(path, obs, mu, action):
    n, n_in = obs.shape
    b = bytearray(struct.pack("<III", n, n_in, mu.shape[1]))
    for i in range(n):
        for v in (obs[i], mu[i], action[i]):
            b += v.numpy().astype("<f8").tobytes()
    Path(path).write_bytes(bytes(b))


def build(out, name, sizes, seed, n_samples, n_golden, f64, onnx):
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed + 1)
    actor = make_actor(sizes, gain_last=3.0)
    mean, var = statistics(sizes[0], gen)
    low = -1.0 - torch.rand(sizes[-1], generator=gen, dtype=torch.float64) * 3.0
    high = 1.0 + torch.rand(sizes[-1], generator=gen, dtype=torch.float64) * 3.0
    obs64 = observations(n_samples, mean, var, gen)
    obs32 = obs64.float().double()  # exactly representable in float32

    # float32: everything in float32 as rl_games does (.float() on the float64 statistics)
    model32, mu32, act32 = evaluate(actor, mean, var, obs32, low, high, torch.float32)
    # Golden tolerance (relative to max(1, |mu|)) for the loader's self-check: 1e-4 in float is
    # far above the accumulated round-off of these networks (see tests/policy/mlp) and far below
    # any real corruption; 1e-9 in float64 likewise.
    write_amlp(out / f"{name}_f32.amlp", actor.float(), sizes, torch.float32, mean, var, low, high,
               obs32[:n_golden], mu32[:n_golden], 1e-4)
    write_io(out / f"{name}_io_f32.bin", obs32, mu32, act32)
    if f64:
        model64, mu64, act64 = evaluate(actor, mean, var, obs64, low, high, torch.float64)
        write_amlp(out / f"{name}_f64.amlp", actor.double(), sizes, torch.float64, mean, var, low,
                   high, obs64[:n_golden], mu64[:n_golden], 1e-9)
        write_io(out / f"{name}_io_f64.bin", obs64, mu64, act64)
    if onnx:
        model32 = NormalizedActor(actor.float(), mean.float(), var.float())
        torch.onnx.export(model32, obs32[:1].float(), str(out / f"{name}_f32.onnx"),
                          input_names=["obs"], output_names=["mu"], opset_version=13,
                          dynamic_axes={"obs": {0: "batch"}, "mu": {0: "batch"}})


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent)
    out.mkdir(parents=True, exist_ok=True)
    build(out, "small", [33, 64, 64, 10], 20261214, 64, 4, f64=True, onnx=True)
    build(out, "paper", [33, 512, 256, 128, 10], 20261215, 16, 4, f64=False, onnx=False)


if __name__ == "__main__":
    main()
