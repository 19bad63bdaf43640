"""Deterministic evaluation episodes (used by the training loops and ``drlzoo.evaluate``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from drlzoo.agents import Agent


def obs_tensor(obs: np.ndarray, device: torch.device) -> torch.Tensor:
    """One observation as a batch of one: float32, or uint8 frames as they are (the CNN
    scales them; a float copy would be 4x the bytes for nothing)."""
    t = torch.as_tensor(obs, device=device)
    return (t if t.dtype == torch.uint8 else t.float()).unsqueeze(0)


def run_episodes(
    agent: Agent, env: gym.Env, episodes: int, device: torch.device, seed: int | None = None
) -> np.ndarray:
    """Returns of ``episodes`` deterministic episodes. ``seed`` seeds the first reset only,
    so successive evaluations see different (but reproducible) initial states."""
    returns = np.zeros(episodes)
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed if ep == 0 else None)
        done = False
        while not done:
            action = agent.act(obs_tensor(obs, device), deterministic=True)[0].cpu().numpy()
            if isinstance(env.action_space, gym.spaces.Box):  # a Gaussian mean may overshoot
                action = np.clip(action, env.action_space.low, env.action_space.high)
            obs, reward, terminated, truncated, _ = env.step(action)
            returns[ep] += float(reward)
            done = terminated or truncated
    return returns
