import numpy as np
import pytest
import torch

from drlzoo.buffers import ReplayBuffer


def fill(buf: ReplayBuffer, n: int) -> None:
    for i in range(n):
        buf.add(np.full(3, i), np.full(2, -i), float(i), np.full(3, i + 1), i % 5 == 4)


def test_wraparound_overwrites_oldest() -> None:
    buf = ReplayBuffer(4, (3,), (2,), seed=0)
    fill(buf, 6)  # transitions 0..5 into 4 slots: slots hold 4, 5, 2, 3
    assert len(buf) == 4 and buf.pos == 2
    assert buf.obs[:, 0].tolist() == [4.0, 5.0, 2.0, 3.0]
    assert buf.reward.tolist() == [4.0, 5.0, 2.0, 3.0]
    assert buf.terminated.tolist() == [1.0, 0.0, 0.0, 0.0]  # 4 % 5 == 4
    batch = buf.sample(1000)
    assert set(batch.reward.tolist()) == {2.0, 3.0, 4.0, 5.0}
    # every sampled row is a consistent transition
    assert torch.equal(batch.next_obs[:, 0], batch.obs[:, 0] + 1)
    assert torch.equal(batch.action[:, 0], -batch.obs[:, 0])
    assert torch.equal(batch.reward, batch.obs[:, 0])
    assert torch.equal(batch.obs[torch.arange(1000), 0], buf.obs[batch.indices, 0])
    assert torch.equal(batch.weights, torch.ones(1000))


def test_truncation_keeps_true_final_obs_and_bootstraps() -> None:
    buf = ReplayBuffer(8, (1,), (1,), seed=0)
    final_obs = np.array([42.0])
    # A time-limit cut: not terminated, next_obs is the real last observation, not a reset obs.
    buf.add(np.array([41.0]), np.array([0.5]), 1.0, final_obs, terminated=False)
    batch = buf.sample(4)
    assert torch.all(batch.next_obs == 42.0)
    assert torch.all(batch.terminated == 0.0)


def test_seeded_sampling_is_reproducible_and_state_round_trips() -> None:
    a, b = ReplayBuffer(100, (3,), (2,), seed=7), ReplayBuffer(100, (3,), (2,), seed=7)
    fill(a, 50)
    fill(b, 50)
    assert torch.equal(a.sample(32).indices, b.sample(32).indices)
    state = a.state_dict()
    c = ReplayBuffer(100, (3,), (2,), seed=0)
    c.load_state_dict(state)
    assert len(c) == 50 and c.pos == 50
    assert torch.equal(c.sample(32).indices, a.sample(32).indices)
    assert torch.equal(c.obs[:50], a.obs[:50])


def test_empty_and_bad_capacity() -> None:
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, (1,), (1,))
    with pytest.raises(RuntimeError, match="empty"):
        ReplayBuffer(4, (1,), (1,)).sample(2)


@pytest.mark.parametrize("action_dtype", [torch.float32, torch.int64])
def test_cpu_writes_through_numpy_store_the_bits_torch_indexing_stores(
        action_dtype: torch.dtype) -> None:
    """The CPU buffer writes rows through NumPy views (a speed lever); the stored bits must
    be those of the tensor writes it replaced, also for the casts: float64 observations
    and rewards to float32, the n-step discount, int actions, tensors as inputs."""
    rng = np.random.default_rng(0)
    fast = ReplayBuffer(64, (5,), (2,), seed=0, action_dtype=action_dtype, n_step=3,
                        gamma=0.97)
    ref = ReplayBuffer(64, (5,), (2,), seed=0, action_dtype=action_dtype, n_step=3,
                       gamma=0.97)
    assert fast._rows is not None
    ref._rows = None  # the torch-indexing path (the one a CUDA buffer takes)
    for i in range(100):  # wraps around the 64 slots
        obs, nxt = rng.standard_normal(5) * 1e3, rng.standard_normal(5) / 7
        action = (rng.standard_normal(2) if action_dtype == torch.float32
                  else rng.integers(0, 4, 2))
        if i % 3 == 0:
            obs = torch.as_tensor(obs)
        reward = float(rng.standard_normal()) / 3
        for buf in (fast, ref):
            buf.add(obs, action, reward, nxt, i % 11 == 10, i % 17 == 16)
    assert fast.size == ref.size == 64 and fast.pos == ref.pos
    for name in ("obs", "action", "reward", "next_obs", "terminated", "discount"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert a.dtype == b.dtype and a.numpy().tobytes() == b.numpy().tobytes(), name
