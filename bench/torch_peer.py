#!/usr/bin/env python3
"""The PyTorch peer of bench_planner's BM_CemIteration and bench_train's
BM_WorldModelEpoch1M: the same networks, sizes and arithmetic written the
PyTorch way (CPU, float32, eager mode), so docs/BENCHMARKS.md can state a ratio
measured in one run (bench/compare_torch.sh runs both back to back).

- cem_iteration: one CEM iteration at N = 200, K = 20, H = 30 — sample the
  controls, roll the decoder (6 -> 128 -> 128 -> 4, LayerNorm + ReLU) over the
  horizon, run the classifier (same shape, one output) on every step, min over
  t, the paper's cost, top-K elites and the refit — the work of
  CemPlanner::iterate with the paper's preset.
- wm_epoch: one epoch of the latent-action VAE (encoder 8 -> 128 -> 128 -> 4,
  decoder 6 -> 128 -> 128 -> 4) over N random transitions, batch 256, Adam, as
  WorldModelTrainer; reported per 1M samples.

Threads: 1 by default (torch.set_num_threads), as the C++ single-core rows.
Optional: needs python3-torch (apt-get install python3-torch); never part of
the README's two commands. Prints one JSON object.
"""
import argparse
import json
import time

import torch
from torch import nn


def mlp(inp, hidden, out):
    return nn.Sequential(
        nn.Linear(inp, hidden), nn.LayerNorm(hidden), nn.ReLU(),
        nn.Linear(hidden, hidden), nn.LayerNorm(hidden), nn.ReLU(),
        nn.Linear(hidden, out))


@torch.no_grad()
def cem_iteration(decoder, classifier, mean, std, state, goal, n=200, k=20, h=30, latent=2):
    controls = mean + std * torch.randn(n, h, latent)
    s = state.expand(n, 4)
    states, inputs = [s], []
    for t in range(h):
        z = controls[:, t, :]
        x = torch.cat([s, z], dim=1)
        inputs.append(x)
        s = s + decoder(x)  # the decoder predicts the normalised delta
        states.append(s)
    logits = classifier(torch.cat(inputs, dim=0)).view(h, n)
    min_safety = torch.sigmoid(logits.min(dim=0).values)
    end = states[-1]
    cost = (end[:, 1] - goal[1]) ** 2 + (end[:, 0] - goal[0]) ** 2 + (1.0 - min_safety)
    elites = controls[torch.topk(cost, k, largest=False).indices]
    return elites.mean(dim=0), elites.std(dim=0).clamp_min(1e-3)


def time_cem(iterations, warmup=5):
    torch.manual_seed(0)
    decoder, classifier = mlp(6, 128, 4).eval(), mlp(6, 128, 1).eval()
    mean, std = torch.zeros(30, 2), torch.ones(30, 2)
    state, goal = torch.tensor([[9.5, 3.0, 0.0, 0.0]]), torch.tensor([9.5, 15.5])
    for _ in range(warmup):
        cem_iteration(decoder, classifier, mean, std, state, goal)
    start = time.perf_counter()
    for _ in range(iterations):
        m, s = cem_iteration(decoder, classifier, mean, std, state, goal)
    return (time.perf_counter() - start) / iterations * 1e3


def time_wm_epoch(samples, batch=256):
    torch.manual_seed(0)
    encoder, decoder = mlp(8, 128, 4), mlp(6, 128, 4)
    params = list(encoder.parameters()) + list(decoder.parameters())
    opt = torch.optim.Adam(params, lr=1e-3)
    data = torch.randn(samples, 8)
    order = torch.randperm(samples)
    start = time.perf_counter()
    for b in range(0, samples, batch):
        x = data[order[b:b + batch]]
        enc = encoder(x)
        mu, logvar = enc[:, :2], enc[:, 2:]
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
        pred = decoder(torch.cat([x[:, :4], z], dim=1))
        rec = ((pred - x[:, 4:]) ** 2).mean()
        kl = (-0.5 * (1 + logvar - mu ** 2 - logvar.exp())).sum(dim=1).mean()
        loss = rec + 1e-3 * kl
        opt.zero_grad()
        loss.backward()
        opt.step()
    return (time.perf_counter() - start) * 1e6 / samples


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--cem-iterations", type=int, default=200)
    ap.add_argument("--wm-samples", type=int, default=200_000,
                    help="samples of the timed epoch (the figure is scaled to 1M)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    out = {"torch": torch.__version__, "threads": args.threads,
           "cem_iteration_ms": time_cem(args.cem_iterations),
           "wm_epoch_s_per_1M": time_wm_epoch(args.wm_samples)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
