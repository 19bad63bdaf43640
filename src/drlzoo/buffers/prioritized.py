"""Proportional prioritized experience replay (Schaul et al. 2016, "Prioritized Experience
Replay", ICLR; Section 3.3 and Appendix B.2.1), as a sampler for ``ReplayBuffer``.

Transition ``i`` with TD error ``delta_i`` has priority and sampling probability

    p_i = (|delta_i| + eps)^alpha,        P(i) = p_i / sum_k p_k,

and its loss is scaled by the normalised importance-sampling weight

    w_i = (N * P(i))^(-beta) / max_j w_j,

where ``N`` counts the sampleable transitions and ``beta`` is annealed linearly from
``beta0`` to 1 over training (Section 3.4). ``alpha = 0`` is uniform sampling; ``beta = 1``
fully corrects the bias that non-uniform sampling puts into the expected update.

The priorities live in a :class:`SumTree`: a sum tree makes drawing ``i`` with probability
``P(i)`` a walk from the root to a leaf, and a min tree beside it gives ``min_j p_j``, i.e.
``max_j w_j``, without a pass over the buffer. Both are O(log n) per update and per draw,
and every operation here runs over a whole batch at once, one numpy pass per tree level.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import torch
from torch import Tensor

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


class SumTree:
    """A complete binary tree over ``capacity`` leaves holding both subtree sums and minima.

    Node ``1`` is the root, node ``k`` has children ``2k`` and ``2k + 1``, and leaf ``i`` is
    node ``n + i`` where ``n`` is ``capacity`` rounded up to a power of two (so every level
    is a contiguous slice and the padding leaves simply stay empty). A leaf of value 0 is
    *empty*: it counts 0 in the sum tree and +inf in the min tree, so ``min()`` is the
    minimum over the leaves that hold a transition.

    Parents are always recomputed from their children (never adjusted by a delta), so
    rounding errors cannot accumulate over millions of updates.
    """

    def __init__(self, capacity: int) -> None:
        if capacity <= 0:
            raise ValueError(f"sum tree capacity must be positive, got {capacity}")
        self.capacity = capacity
        self._n = 1 << (capacity - 1).bit_length()  # leaves, rounded up to a power of two
        self._depth = self._n.bit_length() - 1  # levels below the root
        self._sum: FloatArray = np.zeros(2 * self._n, dtype=np.float64)
        self._min: FloatArray = np.full(2 * self._n, np.inf, dtype=np.float64)

    @staticmethod
    def _check_values(values: FloatArray) -> None:
        # A NaN or negative priority would silently corrupt every sum above it.
        if not np.all(np.isfinite(values) & (values >= 0)):
            raise ValueError("sum tree values must be finite and non-negative")

    def update(self, indices: npt.ArrayLike, values: npt.ArrayLike) -> None:
        """Set leaves ``indices`` to ``values`` (0 empties a leaf), then recompute their
        ancestors level by level. Duplicate indices are safe: the last write wins."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        val = np.asarray(values, dtype=np.float64).reshape(-1)
        if idx.shape != val.shape:
            raise ValueError(f"{idx.size} indices but {val.size} values")
        if idx.size == 0:
            return
        if idx.min() < 0 or idx.max() >= self.capacity:
            raise IndexError(f"sum tree indices must lie in [0, {self.capacity})")
        self._check_values(val)
        # numpy does not promise which duplicate of a fancy assignment lands, so keep the last
        # occurrence explicitly: the first occurrence in the reversed arrays.
        uniq, first_in_reversed = np.unique(idx[::-1], return_index=True)
        val = val[::-1][first_in_reversed]
        pos = uniq + self._n
        self._sum[pos] = val
        self._min[pos] = np.where(val > 0, val, np.inf)
        for _ in range(self._depth):
            pos = pos >> 1
            # ``pos`` is sorted (np.unique sorts), so siblings' shared parent is adjacent.
            keep = np.empty(pos.size, dtype=bool)
            keep[0] = True
            np.not_equal(pos[1:], pos[:-1], out=keep[1:])
            pos = pos[keep]
            left = 2 * pos
            self._sum[pos] = self._sum[left] + self._sum[left + 1]
            self._min[pos] = np.minimum(self._min[left], self._min[left + 1])

    def set(self, index: int, value: float) -> None:
        """Set one leaf: a scalar fast path for the buffer's per-step ``on_add``, where the
        numpy overhead of :meth:`update` on a one-element batch would dominate."""
        if not 0 <= index < self.capacity:
            raise IndexError(f"sum tree index {index} outside [0, {self.capacity})")
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"sum tree values must be finite and non-negative, got {value}")
        s, m = self._sum, self._min
        pos = index + self._n
        s[pos] = value
        m[pos] = value if value > 0 else np.inf
        while pos > 1:
            pos >>= 1
            s[pos] = s[2 * pos] + s[2 * pos + 1]
            m[pos] = min(m[2 * pos], m[2 * pos + 1])

    def set_all(self, values: npt.ArrayLike) -> None:
        """Replace all ``capacity`` leaves and rebuild every internal node, one slice per
        level (used when loading a checkpoint)."""
        val = np.asarray(values, dtype=np.float64).reshape(-1)
        if val.size != self.capacity:
            raise ValueError(f"expected {self.capacity} leaf values, got {val.size}")
        self._check_values(val)
        n = self._n
        self._sum[:] = 0.0
        self._min[:] = np.inf
        self._sum[n : n + self.capacity] = val
        self._min[n : n + self.capacity] = np.where(val > 0, val, np.inf)
        lo = n
        while lo > 1:
            lo >>= 1  # the level's nodes [lo, 2 lo) have children [2 lo, 4 lo)
            left, right = slice(2 * lo, 4 * lo, 2), slice(2 * lo + 1, 4 * lo, 2)
            self._sum[lo : 2 * lo] = self._sum[left] + self._sum[right]
            self._min[lo : 2 * lo] = np.minimum(self._min[left], self._min[right])

    def total(self) -> float:
        """Sum of all leaves."""
        return float(self._sum[1])

    def min(self) -> float:
        """Minimum over non-empty leaves (+inf when all are empty)."""
        return float(self._min[1])

    def get(self, indices: npt.ArrayLike) -> FloatArray:
        """Leaf values at ``indices``."""
        return self._sum[np.asarray(indices, dtype=np.int64) + self._n]

    def leaves(self, n: int) -> FloatArray:
        """A copy of the first ``n`` leaf values."""
        return self._sum[self._n : self._n + n].copy()

    def find(self, prefix_sums: npt.ArrayLike) -> IntArray:
        """For each prefix sum ``s``, the leaf ``i`` with ``sum_{k<i} p_k <= s < sum_{k<=i} p_k``.

        One descent for the whole batch: at each level a point goes right (subtracting the
        left subtree's sum) iff it is at least the left sum. Floating-point rounding can make
        ``s`` reach a subtree's sum (e.g. ``s`` equal to ``total()``, or after the
        subtractions), which would walk into empty leaves; so a point never enters a child of
        sum 0. Since we start at a root of positive sum, every node entered has a positive
        sum, and the leaf reached has value > 0 and index < capacity (padding is empty).
        """
        if not self._sum[1] > 0:
            raise ValueError("cannot search a sum tree whose total is 0")
        s = np.array(prefix_sums, dtype=np.float64).reshape(-1)  # a copy: updated in place
        node = np.ones(s.size, dtype=np.int64)
        for _ in range(self._depth):
            left = 2 * node
            left_sum = self._sum[left]
            right_sum = self._sum[left + 1]
            go_right = ((s >= left_sum) & (right_sum > 0)) | (left_sum <= 0)
            s -= np.where(go_right, left_sum, 0.0)
            node = left + go_right
        return node - self._n


class PrioritizedSampler:
    """Proportional prioritized replay (Schaul et al. 2016), a ``Sampler`` for ``ReplayBuffer``.

    - ``on_add(i)`` gives slot ``i`` the largest priority set so far (1 at first), so every
      new transition is replayed at least once (Algorithm 1, line 6).
    - ``update_priorities`` sets ``p_i = (|delta_i| + eps)^alpha`` for the replayed batch.
    - ``sample`` is stratified (Appendix B.2.1): ``[0, total)`` is cut into ``batch_size``
      equal segments and one point is drawn uniformly in each, which lowers the variance of
      the batch composition compared with independent draws.
    - ``set_progress(f)`` anneals ``beta = beta0 + (1 - beta0) f`` to 1 by the end of training.

    The paper's Atari defaults are ``alpha = 0.6`` and ``beta0 = 0.4`` (Table 3, proportional
    variant). ``eps > 0`` keeps a transition with zero TD error sampleable, and lets a zero
    priority mean "no transition here" (``on_remove``).
    """

    def __init__(
        self,
        capacity: int,
        alpha: float = 0.6,
        beta0: float = 0.4,
        eps: float = 1e-6,
        seed: int = 0,
        device: torch.device | str = "cpu",
    ) -> None:
        if alpha < 0:
            raise ValueError(f"alpha must be >= 0, got {alpha}")
        if not 0 <= beta0 <= 1:
            raise ValueError(f"beta0 must lie in [0, 1], got {beta0}")
        if eps <= 0:
            raise ValueError(f"eps must be > 0, got {eps}")
        self.capacity = capacity
        self.alpha, self.beta0, self.eps = alpha, beta0, eps
        self.beta = beta0
        self.device = torch.device(device)
        self.tree = SumTree(capacity)
        self.rng = np.random.default_rng(seed)
        self.max_priority = 1.0  # max p_i ever set: what a new transition gets
        self.count = 0  # N: slots with non-zero priority

    # --- slot bookkeeping (called by the buffer) -------------------------------------------

    def on_add(self, index: int) -> None:
        """A new transition in slot ``index``: give it the maximum priority so far."""
        if self.tree.get(index) == 0:
            self.count += 1
        self.tree.set(index, self.max_priority)

    def on_remove(self, index: int) -> None:
        """Slot ``index`` can no longer be sampled: priority 0 (sum) / +inf (min)."""
        if self.tree.get(index) > 0:
            self.count -= 1
            self.tree.set(index, 0.0)

    # --- priorities ------------------------------------------------------------------------

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        """Set ``p_i = (|delta_i| + eps)^alpha`` for the replayed ``indices``.

        Slots removed since they were sampled keep priority 0: an update must not revive a
        transition whose data is gone. (A duplicated index takes its last TD error.)
        """
        idx = indices.detach().reshape(-1).to("cpu", torch.int64).numpy()
        delta = td_errors.detach().reshape(-1).to("cpu", torch.float64).numpy()
        if idx.shape != delta.shape:
            raise ValueError(f"{idx.size} indices but {delta.size} TD errors")
        priority = (np.abs(delta) + self.eps) ** self.alpha
        live = self.tree.get(idx) > 0
        if not live.all():
            idx, priority = idx[live], priority[live]
        if idx.size == 0:
            return
        self.tree.update(idx, priority)
        self.max_priority = max(self.max_priority, float(priority.max()))

    def set_progress(self, fraction: float) -> None:
        """Anneal ``beta = beta0 + (1 - beta0) * clip(fraction, 0, 1)`` (Section 3.4)."""
        self.beta = self.beta0 + (1.0 - self.beta0) * min(max(fraction, 0.0), 1.0)

    # --- sampling --------------------------------------------------------------------------

    def sample(self, size: int, batch_size: int) -> tuple[Tensor, Tensor]:
        """``batch_size`` stratified draws with ``P(i) = p_i / sum_k p_k`` and their weights.

        ``size`` is not needed: only slots the buffer has written (``< size``) hold priority.
        With ``P(i) = p_i / total`` and ``max_w = (N p_min / total)^(-beta)``,

            w_i = (N P(i))^(-beta) / max_w = (p_min / p_i)^beta <= 1,

        ``N`` and the total cancel, so the weights are computed in that exact form.
        """
        total = self.tree.total()
        if self.count == 0 or not total > 0:
            raise RuntimeError("cannot sample: no transition has a non-zero priority")
        segment = total / batch_size
        points = (np.arange(batch_size) + self.rng.random(batch_size)) * segment
        idx = self.tree.find(points)
        weights = (self.tree.min() / self.tree.get(idx)) ** self.beta
        return (
            torch.from_numpy(idx).to(self.device),
            torch.from_numpy(weights.astype(np.float32)).to(self.device),
        )

    # --- checkpointing ---------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Plain tensors, numbers and dicts only, so ``torch.load(weights_only=True)`` works.
        Only the leaves are saved; the internal nodes are rebuilt on load."""
        return {
            "priorities": torch.from_numpy(self.tree.leaves(self.capacity)),
            "max_priority": self.max_priority,
            "beta": self.beta,
            "count": self.count,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        priorities = state["priorities"].to("cpu", torch.float64).numpy()
        if priorities.size != self.capacity:
            raise ValueError(
                f"sampler capacity mismatch: checkpoint {priorities.size}, config {self.capacity}"
            )
        count = int(state["count"])
        if count != int(np.count_nonzero(priorities)):
            raise ValueError("corrupt sampler state: count disagrees with the priorities")
        self.tree.set_all(priorities)
        self.max_priority = float(state["max_priority"])
        self.beta = float(state["beta"])
        self.count = count
        self.rng.bit_generator.state = state["rng"]
