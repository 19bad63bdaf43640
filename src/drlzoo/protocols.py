"""The contracts between the layers, in one place (docs/architecture.md, "Layers").

Loops are written against these protocols, never against an algorithm's class, and agents
and storages satisfy them structurally (no base classes): a new algorithm joins by matching
one agent protocol and naming its loop and storage in ``drlzoo.registry``.

- ``Agent``: what evaluation and ``drlzoo.evaluate`` need.
- ``OffPolicyAgent``: learns from sampled replay batches (``loops/off_policy.py``).
- ``OnPolicyAgent``: acts for rollouts and learns from them (``loops/on_policy.py``).
- ``HogwildAgent``: an on-policy agent whose worker processes share its parameters
  (``loops/asynchronous.py``).
- ``ParameterServerAgent``: an on-policy agent whose remote actors compute gradients that
  its learner applies (``loops/ray_workers.py``); ``AsyncAgent``: both, what the
  asynchronous loop's two backends need.
- ``RecurrentActor``: an agent with memory (DRQN), whose acting state the off-policy loop
  hands to the storage with each transition (R2D2's stored state).
- ``ReplayStorage``: what the off-policy loop needs from a replay buffer;
  ``buffers.ReplayBuffer``, ``buffers.FrameStackReplayBuffer`` and
  ``buffers.SequenceReplayBuffer`` satisfy it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from torch import Tensor

from drlzoo.buffers.replay import Batch
from drlzoo.buffers.rollout import RolloutBatch


@runtime_checkable
class Agent(Protocol):
    """Any trained policy. Agents never touch an environment.

    Optionally, a class attribute ``ACTING_PARTS``: the entries of ``state_dict()`` that
    acting needs (``checkpoints/best.pt`` keeps only those; ``runs/checkpoint.py``'s
    ``policy_state_dict``). Without it, every entry but the optimizers' states is kept."""

    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        """Actions for a batch of observations (``(B, *obs_shape) -> (B, *act_shape)``)."""
        ...

    def reset(self, evaluation: bool = False) -> None:
        """Called at the start of every episode: by the training loop (``evaluation=False``,
        e.g. OU noise restarts) and by evaluation (``evaluation=True``). A recurrent agent
        zeroes the state of that stream; the other stream's state is left alone, so an
        evaluation in the middle of a training episode does not disturb it."""
        ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


@runtime_checkable
class OffPolicyAgent(Agent, Protocol):
    """A replay-based learner (DQN family, DDPG, TD3, SAC)."""

    def update(self, batch: Batch) -> dict[str, Tensor]:
        """One gradient step; returns detached scalar metrics (reduced by the loop). A
        TD learner sets ``batch.td_errors`` (per-sample ``|TD error|``) for the sampler."""
        ...

    def set_progress(self, fraction: float) -> None:
        """Called every env step with ``step / total_steps`` (schedules such as DQN's
        epsilon are functions of it, so they resume with the step counter)."""
        ...


@runtime_checkable
class RecurrentActor(Protocol):
    """An agent whose actions depend on a recurrent state it carries between ``act`` calls."""

    def acting_state(self) -> Tensor:
        """``(state_size,)``: the training stream's state now, i.e. the state the next
        ``act`` starts from. The off-policy loop stores it with the transition of that step,
        so a sequence sampled later can start from it (R2D2's stored state)."""
        ...


@runtime_checkable
class OnPolicyAgent(Agent, Protocol):
    """A rollout-based learner (A2C, TRPO). Every method takes raw observations, except
    where ``normalized=True`` says they went through ``normalize`` already."""

    def step(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """``(action, log pi(action|s), normalised s)`` for one step of every env; the
        rollout stores the normalised observation, as the policy saw it."""
        ...

    def values(self, obs: Tensor, normalized: bool = False) -> Tensor:
        """``V(s)`` of a batch of observations."""
        ...

    def normalize(self, obs: Tensor) -> Tensor:
        """Observations through the agent's frozen running statistics (as is without)."""
        ...

    def update(self, batch: RolloutBatch) -> dict[str, Tensor]:
        """Learn from one rollout; returns detached scalar metrics."""
        ...

    def set_progress(self, fraction: float) -> None:
        """The fraction of ``total_steps`` done, before each update (PPO's schedules)."""
        ...


@runtime_checkable
class HogwildAgent(OnPolicyAgent, Protocol):
    """An on-policy learner whose worker processes learn into shared parameters (A3C). The
    main process's agent shares its state; each worker builds an agent of the same class
    and attaches it to that state, then ``sync``, rolls out and ``update``s in a loop."""

    def share_memory_(self) -> dict[str, Any]:
        """Move what the workers share into shared memory; returns it (tensors, modules)
        for ``attach``. Called once, in the main process, before any worker starts."""
        ...

    def attach(self, shared: dict[str, Any]) -> None:
        """Worker side: act with a local copy of ``shared``; ``update`` learns into it."""
        ...

    def sync(self) -> None:
        """Copy the shared parameters into the local copy (before each rollout)."""
        ...


@runtime_checkable
class ParameterServerAgent(OnPolicyAgent, Protocol):
    """An on-policy learner whose actors share no memory with it (A3C on Ray): each actor
    builds an agent of the same class, loads the weights it is sent, rolls out and computes
    a gradient; the learner applies the gradients in the order they arrive."""

    def weights(self) -> Tensor:
        """The learner's parameters, flat (sent to an actor with each call)."""
        ...

    def load_weights(self, weights: Tensor) -> None:
        """Actor side: act and compute gradients at ``weights`` from now on."""
        ...

    def gradient(self, batch: RolloutBatch) -> tuple[Tensor, dict[str, Tensor]]:
        """Actor side: the flat gradient of the loss on one rollout, and detached metrics."""
        ...

    def apply_gradient(self, gradient: Tensor) -> Tensor:
        """Learner side: one optimizer step with an actor's gradient; returns its norm."""
        ...


@runtime_checkable
class AsyncAgent(HogwildAgent, ParameterServerAgent, Protocol):
    """What the asynchronous loop asks of an agent: either backend can run it."""


@runtime_checkable
class ReplayStorage(Protocol):
    """What the off-policy loop needs from a replay buffer."""

    def __len__(self) -> int: ...

    def add(
        self, obs: np.ndarray | Tensor, action: np.ndarray | Tensor, reward: float,
        next_obs: np.ndarray | Tensor, terminated: bool, truncated: bool = False,
    ) -> None:
        """One env step; ``next_obs`` is the true next observation, also on truncation."""
        ...

    def end_episode(self) -> None:
        """The loop cut the episode without termination (a checkpoint boundary)."""
        ...

    def sample(self, batch_size: int) -> Batch: ...

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        """Prioritized replay learns from the TD errors; a no-op for uniform sampling."""
        ...

    def set_progress(self, fraction: float) -> None: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...
