"""n-step returns, computed once, at insertion time.

For a transition starting at step ``t`` whose window holds ``m <= n`` steps,

    R_t = sum_{k=0}^{m-1} gamma^k r_{t+k},    target = R_t + gamma^m (1 - d) V(s_{t+m}),

and the buffer stores ``(s_t, a_t, R_t, s_{t+m}, d, gamma^m)``. The window is ``n`` steps
unless the episode ends inside it: on termination ``d = 1`` (no bootstrap); on truncation
(a time limit, or the loop cutting an episode at a checkpoint) ``d = 0`` and the target
bootstraps from the true final observation, with the shorter window's ``gamma^m``.
With ``n = 1`` this is the ordinary one-step transition.

The accumulator does not know what a transition *is*: ``start`` and ``end`` are whatever the
buffer needs (``(obs, action)`` and ``next_obs`` for vector observations, slot numbers for
the Atari frame store), so every buffer shares this one implementation.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class NStepTransition:
    start: Any  # what the transition starts from (s_t, a_t), in the buffer's terms
    reward: float  # R_t, the discounted sum of the window's rewards
    end: Any  # what it bootstraps from (s_{t+m})
    terminated: bool  # s_{t+m} is terminal: no bootstrap
    discount: float  # gamma^m


class NStepAccumulator:
    """Turns a stream of one-step transitions into n-step ones (see the module docstring)."""

    def __init__(self, n: int, gamma: float) -> None:
        if n < 1:
            raise ValueError(f"n_step must be >= 1, got {n}")
        self.n, self.gamma = n, gamma
        self._pending: deque[tuple[Any, float]] = deque()
        self._last_end: Any = None

    def __len__(self) -> int:
        return len(self._pending)

    def _emit(self, end: Any, terminated: bool) -> NStepTransition:
        ret, factor = 0.0, 1.0
        for _, r in self._pending:
            ret += factor * r
            factor *= self.gamma
        start, _ = self._pending.popleft()
        return NStepTransition(start, ret, end, terminated, factor)

    def push(
        self, start: Any, reward: float, end: Any, terminated: bool, truncated: bool
    ) -> list[NStepTransition]:
        """One env step ``(start, r, end)``; returns the transitions whose window is now
        complete (none, one, or, when the episode ends, every pending one)."""
        self._pending.append((start, float(reward)))
        self._last_end = end
        if terminated or truncated:
            return [self._emit(end, terminated) for _ in range(len(self._pending))]
        if len(self._pending) == self.n:
            return [self._emit(end, False)]
        return []

    def flush(self) -> list[NStepTransition]:
        """End the episode here without termination (the loop cut it): every pending
        transition bootstraps from the last observation seen."""
        return [self._emit(self._last_end, False) for _ in range(len(self._pending))]
