#!/usr/bin/env python3
"""PyTorch side of `physhsi bench learn --pytorch <python>`: the same updates at the same sizes.

Every measurement mirrors one of `core/learn/src/bench.rs` on random data, with
`torch.set_num_threads(t)` for each requested thread count:

* PPO: actor 615 -> [512, 256, 256] -> 29 and a dual critic 700 -> [512, 256, 256] -> 2, ELU;
  one update over 98,304 samples (4096 envs x 24 steps), 5 epochs x 4 minibatches: Gaussian
  log-probabilities with a learned std, the KL to the old policy, the clipped surrogate (0.2) with
  the entropy bonus (0.01), the clipped value loss (0.2, coefficient 1), the global gradient norm
  clipped to 1, Adam. `ppo_samples_per_s` = samples x epochs / wall time.
* Discriminator: 610 -> [512, 256, 256] -> 1, ReLU, BCE on 4096 policy + 4096 reference windows,
  Adam, 20 updates, with the gradient penalty on the reference windows (weight 1) and without.
* Actor batch-1 latency: single-observation forward passes under `torch.inference_mode`.
* Off-policy: one critic step of two C51 critics (101 atoms, support [-10, 40]) 700 ->
  [512, 256, 128], with their target copies and a target actor 615 -> [256, 128] -> 29 (tanh),
  on a batch of 1024 (target noise 0.2 clipped at 0.5, Polyak 0.05), then an actor step;
  milliseconds per update.

Prints one JSON object: {"torch": version, "threads": {"1": {...}, "2": {...}}}.
"""

import argparse
import json
import time

import torch
from torch import nn

ENVS, STEPS, ACTOR_IN, CRITIC_IN, ACTIONS = 4096, 24, 615, 700, 29
HIDDEN = [512, 256, 256]
EPOCHS, MINIBATCHES = 5, 4
CLIP, VALUE_CLIP, VALUE_COEF, ENTROPY_COEF, MAX_GRAD_NORM = 0.2, 0.2, 1.0, 0.01, 1.0
DISC_IN, DISC_BATCH, DISC_UPDATES = 610, 4096, 20
LATENCY_REPS = 5000
OFF_BATCH, OFF_UPDATES, ATOMS, V_MIN, V_MAX, GAMMA, TAU = 1024, 6, 101, -10.0, 40.0, 0.97, 0.05


def mlp(inputs, hidden, outputs, activation):
    layers, width = [], inputs
    for h in hidden:
        layers += [nn.Linear(width, h), activation()]
        width = h
    layers.append(nn.Linear(width, outputs))
    return nn.Sequential(*layers)


def uniform(*shape):
    return torch.rand(*shape) * 2.0 - 1.0


def ppo_samples_per_s():
    n = ENVS * STEPS
    actor = mlp(ACTOR_IN, HIDDEN, ACTIONS, nn.ELU)
    critic = mlp(CRITIC_IN, HIDDEN, 2, nn.ELU)
    log_std = nn.Parameter(torch.full((ACTIONS,), 0.5).log())
    params = list(actor.parameters()) + list(critic.parameters()) + [log_std]
    opt = torch.optim.Adam(params, lr=1e-3)
    obs, cobs = uniform(n, ACTOR_IN), uniform(n, CRITIC_IN)
    actions, old_means = uniform(n, ACTIONS), uniform(n, ACTIONS)
    old_std = log_std.detach().exp().expand(n, ACTIONS)
    old_lp = torch.distributions.Normal(old_means, old_std).log_prob(actions).sum(-1)
    values, returns, adv = uniform(n, 2), uniform(n, 2), uniform(n)
    size = n // MINIBATCHES
    t0 = time.perf_counter()
    for _ in range(EPOCHS):
        perm = torch.randperm(n)
        for k in range(MINIBATCHES):
            idx = perm[k * size:(k + 1) * size]
            mean = actor(obs[idx])
            std = log_std.exp().expand_as(mean)
            dist = torch.distributions.Normal(mean, std)
            with torch.no_grad():
                torch.distributions.kl_divergence(
                    torch.distributions.Normal(old_means[idx], old_std[idx]), dist
                ).sum(-1).mean()
            ratio = (dist.log_prob(actions[idx]).sum(-1) - old_lp[idx]).exp()
            a = adv[idx]
            surrogate = -torch.min(ratio * a, ratio.clamp(1 - CLIP, 1 + CLIP) * a).mean()
            entropy = dist.entropy().sum(-1).mean()
            v = critic(cobs[idx])
            v_old = values[idx]
            v_clipped = v_old + (v - v_old).clamp(-VALUE_CLIP, VALUE_CLIP)
            r = returns[idx]
            value_loss = torch.max((v - r) ** 2, (v_clipped - r) ** 2).mean()
            loss = surrogate + VALUE_COEF * value_loss - ENTROPY_COEF * entropy
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(params, MAX_GRAD_NORM)
            opt.step()
    return n * EPOCHS / (time.perf_counter() - t0)


def disc_samples_per_s(grad_penalty):
    disc = mlp(DISC_IN, HIDDEN, 1, nn.ReLU)
    opt = torch.optim.Adam(disc.parameters(), lr=1e-4)
    expert, policy = uniform(DISC_BATCH, DISC_IN), uniform(DISC_BATCH, DISC_IN)
    bce = nn.BCEWithLogitsLoss()
    t0 = time.perf_counter()
    for _ in range(DISC_UPDATES):
        x = expert.clone().requires_grad_(grad_penalty > 0)
        d_expert = disc(x)
        loss = bce(d_expert, torch.ones_like(d_expert)) + bce(disc(policy), torch.zeros_like(d_expert))
        if grad_penalty > 0:
            (g,) = torch.autograd.grad(d_expert.sum(), x, create_graph=True)
            loss = loss + grad_penalty * g.pow(2).sum(-1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return 2 * DISC_BATCH * DISC_UPDATES / (time.perf_counter() - t0)


def actor_latency_us():
    actor = mlp(ACTOR_IN, HIDDEN, ACTIONS, nn.ELU)
    obs = uniform(1, ACTOR_IN)
    with torch.inference_mode():
        for _ in range(LATENCY_REPS // 10):
            actor(obs)
        us = []
        for _ in range(LATENCY_REPS):
            t0 = time.perf_counter()
            actor(obs)
            us.append((time.perf_counter() - t0) * 1e6)
    us.sort()
    at = lambda q: us[round((len(us) - 1) * q)]
    return at(0.5), at(0.99)


def off_policy_update_ms():
    support = torch.linspace(V_MIN, V_MAX, ATOMS)
    dz = (V_MAX - V_MIN) / (ATOMS - 1)
    critic_hidden, actor_hidden = [HIDDEN[0], HIDDEN[1], HIDDEN[2] // 2], [HIDDEN[1], HIDDEN[2] // 2]
    critics = [mlp(CRITIC_IN + ACTIONS, critic_hidden, ATOMS, nn.ReLU) for _ in range(2)]
    targets = [mlp(CRITIC_IN + ACTIONS, critic_hidden, ATOMS, nn.ReLU) for _ in range(2)]
    actor = mlp(ACTOR_IN, actor_hidden, ACTIONS, nn.ReLU)
    target_actor = mlp(ACTOR_IN, actor_hidden, ACTIONS, nn.ReLU)
    critic_opt = torch.optim.Adam([p for c in critics for p in c.parameters()], lr=3e-4)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=3e-4)
    b = OFF_BATCH
    obs, cobs, acts = uniform(b, ACTOR_IN), uniform(b, CRITIC_IN), uniform(b, ACTIONS)
    rewards, discounts = torch.rand(b), torch.full((b,), GAMMA)
    next_obs, next_cobs = uniform(b, ACTOR_IN), uniform(b, CRITIC_IN)

    def critic_step():
        with torch.no_grad():
            next_a = torch.tanh(target_actor(next_obs))
            next_a = (next_a + (0.2 * torch.randn_like(next_a)).clamp(-0.5, 0.5)).clamp(-1, 1)
            x = torch.cat([next_cobs, next_a], -1)
            probs = [t(x).softmax(-1) for t in targets]
            q = [(p * support).sum(-1) for p in probs]
            p_next = torch.where((q[0] <= q[1]).unsqueeze(-1), probs[0], probs[1])
            tz = (rewards.unsqueeze(-1) + discounts.unsqueeze(-1) * support).clamp(V_MIN, V_MAX)
            pos = (tz - V_MIN) / dz
            lo, hi = pos.floor().long(), pos.ceil().long()
            target = torch.zeros(b, ATOMS)
            target.scatter_add_(1, lo, p_next * (hi.float() - pos + (lo == hi).float()))
            target.scatter_add_(1, hi, p_next * (pos - lo.float()))
        x = torch.cat([cobs, acts], -1)
        loss = sum(-(target * c(x).log_softmax(-1)).sum(-1).mean() for c in critics)
        critic_opt.zero_grad()
        loss.backward()
        critic_opt.step()
        with torch.no_grad():
            for c, t in zip(critics, targets):
                for p, q in zip(c.parameters(), t.parameters()):
                    q.lerp_(p, TAU)

    def actor_step():
        a = torch.tanh(actor(obs))
        x = torch.cat([cobs, a], -1)
        q = torch.min(*[(c(x).softmax(-1) * support).sum(-1) for c in critics])
        loss = -q.mean()
        actor_opt.zero_grad()
        loss.backward()
        actor_opt.step()

    critic_step()
    t0 = time.perf_counter()
    for _ in range(OFF_UPDATES):
        critic_step()
        actor_step()
    return (time.perf_counter() - t0) * 1e3 / OFF_UPDATES


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", default="1,2", help="thread counts, comma separated")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    report = {"torch": torch.__version__, "threads": {}}
    for t in [int(x) for x in args.threads.split(",")]:
        torch.manual_seed(args.seed)
        torch.set_num_threads(t)
        median, p99 = actor_latency_us()
        report["threads"][str(t)] = {
            "ppo_samples_per_s": ppo_samples_per_s(),
            "disc_gp_samples_per_s": disc_samples_per_s(1.0),
            "disc_nogp_samples_per_s": disc_samples_per_s(0.0),
            "actor_b1_median_us": median,
            "actor_b1_p99_us": p99,
            "off_policy_update_ms": off_policy_update_ms(),
        }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
