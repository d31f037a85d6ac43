"""A CleanRL-style PyTorch TD3 (td3_continuous_action.py's networks, losses and update order),
at the shapes of our `td3.preset = "repo2019"` (ALGORITHMS §3): 256-256 ReLU, batch 256,
Adam 3e-4 for the actor and one Adam over both critics, policy delay 2, target noise 0.2
clipped at 0.5 (times the action scale), tau 0.005, gamma 0.99; one iteration per env step."""

import copy

import torch
from torch import nn
from torch.nn import functional as F


class Critic(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden=256):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim + act_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, 1)

    def forward(self, obs, act):
        x = F.relu(self.fc1(torch.cat([obs, act], 1)))
        x = F.relu(self.fc2(x))
        return self.fc3(x)


class Actor(nn.Module):
    def __init__(self, obs_dim, act_dim, max_action, hidden=256):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc_mu = nn.Linear(hidden, act_dim)
        self.max_action = max_action

    def forward(self, obs):
        x = F.relu(self.fc1(obs))
        x = F.relu(self.fc2(x))
        return torch.tanh(self.fc_mu(x)) * self.max_action


class Td3:
    batch_size = 256

    def __init__(self, obs_dim, act_dim, max_action, lr=3e-4, gamma=0.99, tau=0.005,
                 policy_noise=0.2, noise_clip=0.5, policy_delay=2):
        self.actor = Actor(obs_dim, act_dim, max_action)
        self.qf1, self.qf2 = Critic(obs_dim, act_dim), Critic(obs_dim, act_dim)
        self.actor_target = copy.deepcopy(self.actor)
        self.qf1_target, self.qf2_target = copy.deepcopy(self.qf1), copy.deepcopy(self.qf2)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=lr)
        self.q_optimizer = torch.optim.Adam(list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=lr)
        self.max_action, self.gamma, self.tau = max_action, gamma, tau
        self.policy_noise, self.noise_clip, self.policy_delay = policy_noise, noise_clip, policy_delay
        self.iterations = 0

    def act(self, obs):
        # The deterministic policy's action, as `c2hrl bench learner`'s loop takes.
        with torch.no_grad():
            return self.actor(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))[0].numpy()

    def updates_due(self, _step):
        return 1

    def update(self, batch):
        obs, act, rew, next_obs, done = batch
        self.iterations += 1
        with torch.no_grad():
            noise = (torch.randn_like(act) * self.policy_noise).clamp(-self.noise_clip, self.noise_clip)
            next_act = (self.actor_target(next_obs) + noise * self.max_action).clamp(-self.max_action, self.max_action)
            next_q = torch.min(self.qf1_target(next_obs, next_act), self.qf2_target(next_obs, next_act)).view(-1)
            target = rew + (1.0 - done) * self.gamma * next_q
        q_loss = F.mse_loss(self.qf1(obs, act).view(-1), target) + F.mse_loss(self.qf2(obs, act).view(-1), target)
        self.q_optimizer.zero_grad()
        q_loss.backward()
        self.q_optimizer.step()
        if self.iterations % self.policy_delay == 0:
            actor_loss = -self.qf1(obs, self.actor(obs)).mean()
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
            with torch.no_grad():
                for net, target_net in ((self.actor, self.actor_target), (self.qf1, self.qf1_target), (self.qf2, self.qf2_target)):
                    for p, p_target in zip(net.parameters(), target_net.parameters()):
                        p_target.data.copy_(self.tau * p.data + (1 - self.tau) * p_target.data)
