"""A3C: asynchronous advantage actor-critic, Mnih et al. 2016, "Asynchronous Methods for
Deep Reinforcement Learning" (Sec. 4, Algorithm S3), with Hogwild workers on one machine.

``workers`` actor-learner processes (``loops/asynchronous.py``) share the parameters theta of
the policy and value networks. Each worker has its own environment and its own copy theta',
and repeats (Algorithm S3):

1. synchronise theta' <- theta (``sync``);
2. act for t_max = ``n_steps`` steps, or until the episode ends;
3. compute the n-step returns and advantages (``gae_lambda = 1``; GAE(lambda) with < 1)

       R_t = sum_{k<n} gamma^k r_{t+k} + gamma^n V(s_{t+n}),   A_t = R_t - V(s_t)

   (no bootstrap after a termination, V(final observation) after a time limit);
4. compute, at theta', the gradient of A2C's loss (``agents/a2c.py``; entropy bonus of
   Sec. 4 with weight beta = ``ent_coef``)

       L = -mean(A_t log pi(a_t|s_t)) + vf_coef * mean((R_t - V(s_t))^2) - beta * mean H[pi]

5. apply it to theta without locks (Hogwild, Recht et al. 2011) with RMSProp whose
   statistics are shared by all workers, the variant Sec. 4 and Supplementary 7 found the
   most robust ("shared RMSProp"), after clipping the gradient to a global norm:

       g <- alpha g + (1 - alpha) d^2,   theta <- theta - lr d / (sqrt(g) + eps)

A3C is A2C's update applied asynchronously: the loss, the networks, the observation
statistics and the rollout store are A2C's (``a2c_step``, ``RolloutActor``,
``buffers/rollout.py``); this file adds only the sharing. Policy and value are separate
networks under one loss and one set of statistics, as in A2C; the paper shares the torso of
its Atari network (image observations are not supported yet).

``algo.backend=ray`` (``loops/ray_workers.py``) runs the same Algorithm S3 across machines,
where no memory is shared: step 4 happens in a Ray actor (``gradient``: A2C's loss through
``a2c_backward``, at the weights it was sent, ``load_weights``), and step 5 in the learner
(``apply_gradient``: the same clipped RMSprop step, with the learner's statistics, which
are then the only ones), one arriving gradient at a time: an asynchronous parameter server.
(Sec. 4 runs the actor-learners as threads of one machine "instead of using separate
machines and a parameter server", as Gorila did, Nair et al. 2015; across machines the
learner takes that parameter server's place again.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor

from drlzoo.agents.a2c import A2CConfig, a2c_backward, a2c_optimizer, a2c_step
from drlzoo.agents.onpolicy_common import RolloutActor
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.config import require_positive
from drlzoo.errors import ConfigError

BACKENDS = ("processes", "ray")


@dataclass
class A3CConfig(A2CConfig):
    """A2C's keys (``num_envs`` is the envs of one worker: 1, as in the paper), plus:"""

    workers: int = MISSING  # actor-learner processes (the paper: 16 threads)
    backend: str = "processes"  # processes: torch.multiprocessing on this machine; ray: actors
    ray_address: str | None = None  # backend=ray: a cluster (auto, host:port); None: a local one

    def check(self) -> None:
        super().check()
        require_positive("algo", workers=self.workers)
        if self.backend not in BACKENDS:
            raise ConfigError(f"algo.backend must be one of {', '.join(BACKENDS)}, "
                              f"got {self.backend!r}")
        if self.ray_address is not None and self.backend != "ray":
            raise ConfigError(f"algo.ray_address={self.ray_address} applies to algo.backend=ray "
                              f"only (algo.backend={self.backend})")
        if self.backend == "ray" and self.normalize_obs:
            # The processes share one set of statistics in memory; actors would each keep
            # their own, to be merged by the learner and sent back. Not built yet.
            raise ConfigError("algo.normalize_obs is not supported by algo.backend=ray yet "
                              "(algo.backend=processes supports it)")
        if self.num_envs != 1:
            raise ConfigError(
                f"algo.num_envs must be 1 for algo=a3c, got {self.num_envs}: each worker "
                "steps one env (Algorithm S3); set algo.workers for more actors"
            )
        if self.vector != "sync":
            raise ConfigError("algo.vector does not apply to algo=a3c (each worker is a "
                              "process with one env); leave it at sync")
        if self.normalize_reward:
            # Reward scaling is per env and lives in the loop; across workers it would need
            # statistics kept per worker and collected for checkpoints. Not built yet.
            raise ConfigError("algo.normalize_reward is not supported by algo=a3c yet "
                              "(algo.normalize_obs is)")
        if self.use_sde:
            # gSDE's noise matrices are per env and held between steps; the workers' agents
            # share their modules' memory, buffers included, so one worker's draw would
            # overwrite another's. Not built yet.
            raise ConfigError("algo.use_sde is not supported by algo=a3c yet (a2c, ppo and "
                              "trpo support it)")


class A3C(RolloutActor):
    """In the main process, the networks are theta itself: evaluation acts with them and
    checkpoints save them (with the shared statistics). In a worker (``attach``), they are
    the worker's copy theta', and ``update`` steps the shared theta."""

    PARTS = ("policy", "value", "optimizer")

    def __init__(
        self, cfg: A3CConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        super().__init__(cfg, obs_space, action_space, device, seed)
        self.cfg: A3CConfig = cfg
        self.optimizer = a2c_optimizer(self.policy, self.value, cfg)

    def share_memory_(self) -> dict[str, Any]:
        """Main process, before any worker starts: move theta, the RMSProp statistics and
        step count, and the observation statistics into shared memory (in place), and return
        them for the workers' ``attach``. All of them exist from here on: none is created
        lazily in a worker, where it would be private to that worker."""
        self.optimizer.share_memory_()
        if self.obs_norm is not None:
            self.obs_norm.share_memory()
        return {"optimizer": self.optimizer.shared_tensors(), "obs_norm": self.obs_norm}

    def attach(self, shared: dict[str, Any]) -> None:
        """Worker side: from now on this agent's networks are the worker's copy theta' of
        ``shared`` (what the main process's ``share_memory_`` returned), ``update`` applies
        their gradients to the shared theta, and ``step`` updates the shared observation
        statistics."""
        self.optimizer.use_shared(shared["optimizer"])
        if shared["obs_norm"] is not None:
            self.obs_norm = shared["obs_norm"]
        self.sync()

    def sync(self) -> None:
        """theta' <- theta (a no-op in the main process, where they are one tensor)."""
        self.optimizer.sync()

    def update(self, batch: RolloutBatch) -> dict[str, Tensor]:
        return a2c_step(self.policy, self.value, self.optimizer, batch, self.advantages(batch),
                        self.cfg)

    # -- algo.backend=ray: a parameter server and its actors (loops/ray_workers.py) ------------
    def weights(self) -> Tensor:
        """theta, flat: what the learner sends an actor with each call."""
        return self.optimizer.flat

    def load_weights(self, weights: Tensor) -> None:
        """Actor side: theta' <- the theta it was sent (Algorithm S3, step 1)."""
        self.optimizer.local.copy_(weights)

    def gradient(self, batch: RolloutBatch) -> tuple[Tensor, dict[str, Tensor]]:
        """Actor side: the gradient of A2C's loss at theta' (flat, one tensor, before
        clipping: the learner clips it, as ``update`` would) and the loss terms."""
        metrics = a2c_backward(self.policy, self.value, self.optimizer, batch,
                               self.advantages(batch), self.cfg)
        return self.optimizer.grads.clone(), metrics

    def apply_gradient(self, gradient: Tensor) -> Tensor:
        """Learner side: one clipped RMSprop step of theta with an actor's gradient, the
        step ``update`` takes after its own backward pass; returns the norm before
        clipping."""
        self.optimizer.grads.copy_(gradient)
        return self.optimizer.step()
