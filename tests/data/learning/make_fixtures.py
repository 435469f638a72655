#!/usr/bin/python3
"""Reference fixtures for the learning core (include/aeromanip/learning/), from PyTorch autograd.

Run with Debian's interpreter (python3-torch 1.13):
    /usr/bin/python3 tests/data/learning/make_fixtures.py tests/data/learning

Writes, from fixed seeds:
  ppo_f64.bin, ppo_f32.bin  one PPO minibatch (actor 5-16-12-3 and critic 5-16-12-1, ELU, 48
                            samples) in float64 / float32: weights, inputs, the rl_games losses
                            and the autograd gradient of the total loss for every parameter,
                            the gradient after torch.nn.utils.clip_grad_norm_, and 4 steps of
                            torch.optim.Adam.
The losses are written here from their definitions (rl_games a2c_continuous: clipped surrogate,
clipped value loss, entropy of torch.distributions.Normal, bound loss with soft bound 1.1,
loss = a + 0.5 critic_coef c - entropy_coef e + bounds_coef b; policy_kl), with torch.max and
torch.clamp, so autograd applies PyTorch's own subgradient conventions.

File layout (little-endian): repeated records  u32 name_length, name (ASCII), u32 count,
f64 values[count]. Matrices are stored row-major; a batch is stored sample by sample.
Parameter vectors use the C++ layout: per layer weight [out][in] then bias, actor layers, then
log_std, then critic layers.
"""
import math
import struct
import sys
from pathlib import Path

import torch
from torch import nn

E_CLIP = 0.1
CRITIC_COEF = 2.0
ENTROPY_COEF = 0.003
BOUNDS_COEF = 0.01
SOFT_BOUND = 1.1


def mlp(sizes):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


def linears(net):
    return [m for m in net if isinstance(m, nn.Linear)]


def flat(tensors):
    return torch.cat([t.reshape(-1) for t in tensors])


def params_layout(actor, log_std, critic):
    out = []
    for m in linears(actor):
        out += [m.weight, m.bias]
    out.append(log_std)
    for m in linears(critic):
        out += [m.weight, m.bias]
    return out


class Writer:
    def __init__(self):
        self.buf = bytearray()

    def put(self, name, t):
        v = t.detach().to(torch.float64).reshape(-1).tolist() if torch.is_tensor(t) else list(t)
        self.buf += struct.pack("<I", len(name)) + name.encode("ascii")
        self.buf += struct.pack("<I", len(v)) + struct.pack("<%dd" % len(v), *v)


def ppo_case(dtype, path):
    torch.manual_seed(7)
    O, A, n = 5, 3, 48
    actor = mlp([O, 16, 12, A]).to(dtype)
    critic = mlp([O, 16, 12, 1]).to(dtype)
    with torch.no_grad():
        for m in linears(actor) + linears(critic):
            m.bias.uniform_(-0.3, 0.3)  # non-zero biases: their gradients are tested too
        linears(actor)[-1].weight.mul_(4.0)  # some |mu| beyond the soft bound 1.1
    log_std = nn.Parameter(torch.tensor([-0.4, 0.1, 0.25], dtype=dtype))
    x = (torch.randn(n, O, dtype=torch.float64) * 1.5).clamp(-5, 5).to(dtype)
    with torch.no_grad():
        mu0 = actor(x)
        v0 = critic(x)[:, 0]
    old_mu = (mu0 + 0.15 * torch.randn(n, A, dtype=torch.float64).to(dtype)).detach()
    old_log_std = (log_std + 0.05 * torch.randn(A, dtype=torch.float64).to(dtype)).detach()
    old_sigma = torch.exp(old_log_std).expand(n, A).clone()
    actions = (old_mu + old_sigma * torch.randn(n, A, dtype=torch.float64).to(dtype)).detach()
    old_neglogp = (0.5 * (((actions - old_mu) / old_sigma) ** 2).sum(-1)
                   + 0.5 * math.log(2 * math.pi) * A + old_log_std.sum()).detach()
    old_values = (v0 + 0.12 * torch.randn(n, dtype=torch.float64).to(dtype)).detach()
    returns = (v0 + 0.5 * torch.randn(n, dtype=torch.float64).to(dtype)).detach()
    adv = torch.randn(n, dtype=torch.float64).to(dtype)

    w = Writer()
    w.put("sizes_actor", [O, 16, 12, A])
    w.put("sizes_critic", [O, 16, 12, 1])
    w.put("coefs", [E_CLIP, CRITIC_COEF, ENTROPY_COEF, BOUNDS_COEF, SOFT_BOUND])
    params = params_layout(actor, log_std, critic)
    w.put("params", flat(params))
    w.put("x", x)
    w.put("actions", actions)
    w.put("old_neglogp", old_neglogp)
    w.put("old_values", old_values)
    w.put("advantages", adv)
    w.put("returns", returns)
    w.put("old_mu", old_mu)
    w.put("old_sigma", old_sigma)

    for clip_value in (True, False):
        tag = "clip" if clip_value else "noclip"
        for p in params:
            p.grad = None
        mu = actor(x)
        values = critic(x)[:, 0]
        sigma = torch.exp(mu * 0 + log_std)
        logstd = mu * 0 + log_std
        neglogp = (0.5 * (((actions - mu) / sigma) ** 2).sum(-1)
                   + 0.5 * math.log(2 * math.pi) * A + logstd.sum(-1))
        ratio = torch.exp(old_neglogp - neglogp)
        surr1 = adv * ratio
        surr2 = adv * torch.clamp(ratio, 1.0 - E_CLIP, 1.0 + E_CLIP)
        a_loss = torch.max(-surr1, -surr2).mean()
        if clip_value:
            v_clipped = old_values + (values - old_values).clamp(-E_CLIP, E_CLIP)
            c_loss = torch.max((values - returns) ** 2, (v_clipped - returns) ** 2).mean()
        else:
            c_loss = ((returns - values) ** 2).mean()
        entropy = torch.distributions.Normal(mu, sigma).entropy().sum(-1).mean()
        b_loss = ((torch.clamp_min(mu - SOFT_BOUND, 0.0) ** 2
                   + torch.clamp_max(mu + SOFT_BOUND, 0.0) ** 2).sum(-1)).mean()
        loss = a_loss + 0.5 * c_loss * CRITIC_COEF - entropy * ENTROPY_COEF + b_loss * BOUNDS_COEF
        loss.backward()
        with torch.no_grad():
            s0, s1 = sigma, old_sigma
            kl = (torch.log(s1 / s0 + 1e-5) + (s0 ** 2 + (old_mu - mu) ** 2)
                  / (2.0 * (s1 ** 2 + 1e-5)) - 0.5).sum(-1).mean()
            clip_frac = ((ratio - 1.0).abs() > E_CLIP).to(dtype).mean()
        w.put(tag + "_losses", torch.stack([a_loss, c_loss, entropy, b_loss, loss, kl,
                                            clip_frac]).detach())
        w.put(tag + "_mu", mu)
        w.put(tag + "_values", values)
        w.put(tag + "_grad", flat([p.grad for p in params]))
        if clip_value:
            total = flat([p.grad for p in params]).norm().item()
            norm = torch.nn.utils.clip_grad_norm_(params, 0.25 * total)
            w.put("clip_norm", [norm.item(), 0.25 * total])
            w.put("clipped_grad", flat([p.grad for p in params]))

    # Adam: a parameter vector and four gradient steps, default betas, lr 1e-2, eps 1e-8.
    torch.manual_seed(11)
    p = nn.Parameter(torch.randn(40, dtype=torch.float64).to(dtype))
    w.put("adam_p0", p)
    opt = torch.optim.Adam([p], lr=1e-2, betas=(0.9, 0.999), eps=1e-8)
    for k in range(4):
        g = torch.randn(40, dtype=torch.float64).to(dtype) * (10.0 ** (k - 2))
        p.grad = g.clone()
        opt.step()
        w.put("adam_g%d" % k, g)
        w.put("adam_p%d" % (k + 1), p)
    Path(path).write_bytes(bytes(w.buf))


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    out.mkdir(parents=True, exist_ok=True)
    ppo_case(torch.float64, out / "ppo_f64.bin")
    ppo_case(torch.float32, out / "ppo_f32.bin")


if __name__ == "__main__":
    main()
