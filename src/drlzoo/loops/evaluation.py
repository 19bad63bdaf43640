"""Evaluation episodes, deterministic or ε-greedy (used by the training loops and
``drlzoo.evaluate``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from drlzoo.protocols import Agent


def obs_tensor(obs: np.ndarray, device: torch.device) -> torch.Tensor:
    """One observation as a batch of one: float32, or uint8 frames as they are (the CNN
    scales them; a float copy would be 4x the bytes for nothing)."""
    t = torch.as_tensor(obs, device=device)
    return (t if t.dtype == torch.uint8 else t.float()).unsqueeze(0)


def run_episodes(
    agent: Agent,
    env: gym.Env,
    episodes: int,
    device: torch.device,
    seed: int | None = None,
    epsilon: float = 0.0,
) -> np.ndarray:
    """Returns of ``episodes`` episodes of the agent's deterministic policy. ``seed`` seeds
    the first reset only, so successive evaluations see different (but reproducible) initial
    states.

    ``epsilon > 0``: at each step, with probability ``epsilon``, a uniformly random action
    (``env.action_space.sample()``) instead of the agent's (Nature DQN's Atari evaluation:
    0.05). The agent is asked at every step even then, so a recurrent agent's state follows
    every observation; ``agent.reset(evaluation=True)`` starts each episode. The coin and
    the action both come from the env's action-space RNG, which ``make_env`` seeds and a
    checkpoint saves, so the episodes stay reproducible and a resumed run continues them
    exactly. ``epsilon == 0`` draws nothing from it.
    """
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must lie in [0, 1], got {epsilon}")
    space = env.action_space
    returns = np.zeros(episodes)
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed if ep == 0 else None)
        agent.reset(evaluation=True)
        done = False
        while not done:
            explore = epsilon > 0.0 and space.np_random.random() < epsilon
            action = agent.act(obs_tensor(obs, device), deterministic=True)[0].cpu().numpy()
            if explore:
                action = space.sample()
            elif isinstance(space, gym.spaces.Box):  # a Gaussian mean may overshoot
                action = np.clip(action, space.low, space.high)
            obs, reward, terminated, truncated, _ = env.step(action)
            returns[ep] += float(reward)
            done = terminated or truncated
    return returns
