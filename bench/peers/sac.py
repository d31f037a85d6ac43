"""A SpinningUp-style PyTorch SAC (spinup/algos/pytorch/sac: its actor-critic, losses and update
order), at the shapes of our `sac.preset = "spinup2020"` (ALGORITHMS §4.2): 256-256 ReLU,
batch 100, Adam 1e-3, alpha 0.2 fixed, gamma 0.99, polyak 0.995; 50 updates every 50 env steps.
Polyak averaging covers the critics only, as ours does (SpinningUp's also averages a target
policy it never reads; leaving that out is in PyTorch's favour)."""

import copy
import itertools
import math

import torch
from torch import nn
from torch.nn import functional as F

LOG_STD_MIN, LOG_STD_MAX = -20, 2


def mlp(sizes, output_activation=nn.Identity):
    layers = []
    for j in range(len(sizes) - 1):
        activation = nn.ReLU if j < len(sizes) - 2 else output_activation
        layers += [nn.Linear(sizes[j], sizes[j + 1]), activation()]
    return nn.Sequential(*layers)


class SquashedGaussianActor(nn.Module):
    def __init__(self, obs_dim, act_dim, max_action, hidden=(256, 256)):
        super().__init__()
        self.net = mlp([obs_dim, *hidden], nn.ReLU)
        self.mu_layer = nn.Linear(hidden[-1], act_dim)
        self.log_std_layer = nn.Linear(hidden[-1], act_dim)
        self.max_action = max_action

    def forward(self, obs, deterministic=False, with_logprob=True):
        h = self.net(obs)
        mu = self.mu_layer(h)
        log_std = torch.clamp(self.log_std_layer(h), LOG_STD_MIN, LOG_STD_MAX)
        std = torch.exp(log_std)
        u = mu if deterministic else mu + std * torch.randn_like(mu)
        logp = None
        if with_logprob:
            # The Gaussian's log-density, then the tanh correction in its stable form.
            logp = (-0.5 * ((u - mu) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
            logp -= (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return self.max_action * torch.tanh(u), logp


class QFunction(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden=(256, 256)):
        super().__init__()
        self.q = mlp([obs_dim + act_dim, *hidden, 1])

    def forward(self, obs, act):
        return self.q(torch.cat([obs, act], dim=-1)).squeeze(-1)


class Sac:
    batch_size = 100
    update_every = 50

    def __init__(self, obs_dim, act_dim, max_action, lr=1e-3, gamma=0.99, polyak=0.995, alpha=0.2):
        self.pi = SquashedGaussianActor(obs_dim, act_dim, max_action)
        self.q1, self.q2 = QFunction(obs_dim, act_dim), QFunction(obs_dim, act_dim)
        self.q1_target, self.q2_target = copy.deepcopy(self.q1), copy.deepcopy(self.q2)
        for p in itertools.chain(self.q1_target.parameters(), self.q2_target.parameters()):
            p.requires_grad = False
        self.q_params = list(itertools.chain(self.q1.parameters(), self.q2.parameters()))
        self.pi_optimizer = torch.optim.Adam(self.pi.parameters(), lr=lr)
        self.q_optimizer = torch.optim.Adam(self.q_params, lr=lr)
        self.gamma, self.polyak, self.alpha = gamma, polyak, alpha

    def act(self, obs):
        # The deterministic policy's action, as `c2hrl bench learner`'s loop takes.
        with torch.no_grad():
            a, _ = self.pi(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0), True, False)
            return a[0].numpy()

    def updates_due(self, step):
        return self.update_every if step % self.update_every == 0 else 0

    def update(self, batch):
        obs, act, rew, next_obs, done = batch
        q1, q2 = self.q1(obs, act), self.q2(obs, act)
        with torch.no_grad():
            next_act, next_logp = self.pi(next_obs)
            next_q = torch.min(self.q1_target(next_obs, next_act), self.q2_target(next_obs, next_act))
            backup = rew + self.gamma * (1 - done) * (next_q - self.alpha * next_logp)
        loss_q = ((q1 - backup) ** 2).mean() + ((q2 - backup) ** 2).mean()
        self.q_optimizer.zero_grad()
        loss_q.backward()
        self.q_optimizer.step()

        for p in self.q_params:
            p.requires_grad = False
        pi_act, logp = self.pi(obs)
        q_pi = torch.min(self.q1(obs, pi_act), self.q2(obs, pi_act))
        loss_pi = (self.alpha * logp - q_pi).mean()
        self.pi_optimizer.zero_grad()
        loss_pi.backward()
        self.pi_optimizer.step()
        for p in self.q_params:
            p.requires_grad = True

        with torch.no_grad():
            for net, target_net in ((self.q1, self.q1_target), (self.q2, self.q2_target)):
                for p, p_target in zip(net.parameters(), target_net.parameters()):
                    p_target.data.mul_(self.polyak)
                    p_target.data.add_((1 - self.polyak) * p.data)
