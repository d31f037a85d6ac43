"""What the two PyTorch peers share: the task, the replay memory, and the timing protocol.

The protocol mirrors `c2hrl bench learner` (harness/src/run/bench/learner.rs), so that the two
sides time the same work:
  1. fill the memory with FILL_STEPS transitions of a uniformly random policy on the task;
  2. time `updates` gradient iterations on minibatches sampled from it (updates/s);
  3. time `updates` steps of the training loop past every warm-up: act with the policy
     network (its deterministic action, as ours does: no exploration noise on either side),
     step the task, store the transition, and train on the method's own schedule (env steps/s).
One thread: torch.set_num_threads(1), and the caller sets OMP_NUM_THREADS=1.
"""

import time

import gymnasium as gym
import numpy as np
import torch

# Transitions in the memory the updates sample from (the same as ours).
FILL_STEPS = 5_000


def one_thread():
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)


def make_task(name):
    """The Gymnasium v4 task the researcher's loop would use (time limit and checks included)."""
    return gym.make({"hopper": "Hopper-v4", "walker2d": "Walker2d-v4"}[name])


class ReplayMemory:
    """A ring buffer of float32 transitions, sampled uniformly with replacement (ALGORITHMS §1.6),
    as SpinningUp's and Stable-Baselines3's (CleanRL's) buffers are."""

    def __init__(self, obs_dim, act_dim, capacity, rng):
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.act = np.zeros((capacity, act_dim), dtype=np.float32)
        self.rew = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=np.float32)
        self.capacity, self.size, self.next = capacity, 0, 0
        self.rng = rng

    def push(self, obs, act, rew, next_obs, terminated):
        i = self.next
        self.obs[i], self.act[i], self.rew[i] = obs, act, rew
        self.next_obs[i], self.done[i] = next_obs, float(terminated)
        self.next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch):
        idx = self.rng.integers(0, self.size, size=batch)
        return (
            torch.as_tensor(self.obs[idx]),
            torch.as_tensor(self.act[idx]),
            torch.as_tensor(self.rew[idx]),
            torch.as_tensor(self.next_obs[idx]),
            torch.as_tensor(self.done[idx]),
        )


def fill_randomly(env, memory, steps, seed):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(steps):
        act = env.action_space.sample()
        next_obs, rew, terminated, truncated, _ = env.step(act)
        memory.push(obs, act, rew, next_obs, terminated)
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()


# Untimed updates first: PyTorch's first calls set up its allocator and kernels.
WARM_UP_UPDATES = 20


def prepare(agent_class, task, seed, extra_capacity=0):
    """The task, a fresh agent for it, and a memory filled with FILL_STEPS random transitions
    (room for `extra_capacity` more): what every timing of a peer starts from."""
    torch.manual_seed(seed)
    env = make_task(task)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    agent = agent_class(obs_dim, act_dim, float(env.action_space.high[0]))
    memory = ReplayMemory(obs_dim, act_dim, FILL_STEPS + extra_capacity, np.random.default_rng(seed))
    fill_randomly(env, memory, FILL_STEPS, seed)
    return env, agent, memory


def measure(agent, env, memory, updates):
    """Times `updates` gradient iterations, then `updates` training-loop steps; returns both rates."""
    for _ in range(WARM_UP_UPDATES):
        agent.update(memory.sample(agent.batch_size))
    start = time.perf_counter()
    for _ in range(updates):
        agent.update(memory.sample(agent.batch_size))
    updates_per_sec = updates / (time.perf_counter() - start)

    obs, _ = env.reset()
    start = time.perf_counter()
    for step in range(updates):
        act = agent.act(obs)
        next_obs, rew, terminated, truncated, _ = env.step(act)
        memory.push(obs, act, rew, next_obs, terminated)
        obs = next_obs
        for _ in range(agent.updates_due(step)):
            agent.update(memory.sample(agent.batch_size))
        if terminated or truncated:
            obs, _ = env.reset()
    env_steps_per_sec = updates / (time.perf_counter() - start)
    return updates_per_sec, env_steps_per_sec
