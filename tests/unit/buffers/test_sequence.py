"""Sequence replay (DRQN's bootstrapped random updates): windows of consecutive steps that
never cross an episode start nor the newest stored step, masked rather than clipped."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from drlzoo.buffers.sequence import FrameSequenceReplayBuffer, SequenceReplayBuffer
from drlzoo.envs import make_env
from tests.conftest import train_config

L = 5


def fill(buffer: SequenceReplayBuffer, lengths: list[int]) -> None:
    """Episodes of the given lengths; obs = (episode, step), next_obs = (episode, step+1);
    even episodes terminate, odd ones are truncated (time limit)."""
    for ep, n in enumerate(lengths):
        for t in range(n):
            last = t == n - 1
            buffer.add(np.array([ep, t], np.float32), np.array([0.0]), 1.0,
                       np.array([ep, t + 1], np.float32), last and ep % 2 == 0,
                       last and ep % 2 == 1)


def check_windows(buffer: SequenceReplayBuffer, batch_size: int = 512) -> None:
    batch = buffer.sample(batch_size)
    obs, nxt, mask = batch.obs, batch.next_obs, batch.mask.bool()
    assert obs.shape == (batch_size, L, 2) and mask.shape == (batch_size, L)
    assert bool(mask[:, 0].all())  # the start step is always real
    for b in range(batch_size):
        m = int(mask[b].sum())
        assert bool(mask[b, :m].all()) and not bool(mask[b, m:].any())  # a prefix
        ep, t0 = obs[b, 0]
        # The masked-in steps are consecutive steps of the start's own episode...
        torch.testing.assert_close(obs[b, :m, 0], ep.expand(m))
        torch.testing.assert_close(obs[b, :m, 1], t0 + torch.arange(m, dtype=torch.float32))
        # ... the env's own sequence: each next_obs is the following obs.
        torch.testing.assert_close(nxt[b, : m - 1], obs[b, 1:m])
        # ... and a window stops early only at the next episode's start or the newest step.
        if m < L:
            start, cap = int(batch.indices[b]), buffer.capacity
            at_start = bool(buffer.episode_start[(start + m) % cap])
            at_newest = (start + m - 1) % cap == (buffer.steps.pos - 1) % cap
            assert at_start or at_newest


def test_windows_never_cross_an_episode_start() -> None:
    buffer = SequenceReplayBuffer(1000, (2,), (1,), seq_len=L, seed=0)
    fill(buffer, [3, 7, 1, 12, 5, 2, 9])
    check_windows(buffer)
    batch = buffer.sample(256)
    assert 0 < float(batch.mask.mean()) < 1  # some windows are cut, some are whole


def test_a_full_ring_masks_at_the_write_head() -> None:
    buffer = SequenceReplayBuffer(40, (2,), (1,), seq_len=L, seed=1)
    fill(buffer, [13, 9, 17, 8, 11, 6])  # 64 steps: the ring wrapped
    assert len(buffer) == 40
    check_windows(buffer)
    # A window starting at the newest step is that step alone.
    _, mask = buffer.window_slots(torch.tensor([(buffer.steps.pos - 1) % 40]))
    assert mask.tolist() == [[True, False, False, False, False]]


def test_the_loop_cut_starts_a_new_episode() -> None:
    buffer = SequenceReplayBuffer(100, (2,), (1,), seq_len=L, seed=0)
    for t in range(3):
        buffer.add(np.array([0, t], np.float32), np.array([0.0]), 0.0,
                   np.array([0, t + 1], np.float32), False)
    buffer.end_episode()  # a checkpoint cut: the stream goes on as a new episode
    for t in range(3, 6):
        buffer.add(np.array([0, t], np.float32), np.array([0.0]), 0.0,
                   np.array([0, t + 1], np.float32), False)
    _, mask = buffer.window_slots(torch.tensor([1]))
    assert mask.tolist() == [[True, True, False, False, False]]


def test_state_dict_round_trip_samples_the_same_windows() -> None:
    a = SequenceReplayBuffer(50, (2,), (1,), seq_len=L, seed=3)
    fill(a, [10, 20, 30])
    b = SequenceReplayBuffer(50, (2,), (1,), seq_len=L, seed=99)
    b.load_state_dict(a.state_dict())
    x, y = a.sample(64), b.sample(64)
    for field in ("obs", "next_obs", "mask", "indices", "terminated"):
        assert torch.equal(getattr(x, field), getattr(y, field)), field


def test_a_sampled_window_is_the_env_own_sequence() -> None:
    """Steps of CartPoleNoVel (through the env factory) with a random policy: every
    masked-in window equals a run of consecutive observations of one recorded episode."""
    env = make_env(train_config("algo=drqn", "env=CartPoleNoVel").env, seed=0)
    buffer = SequenceReplayBuffer(400, (2,), (), seq_len=L, seed=0, action_dtype=torch.int64)
    episodes: list[np.ndarray] = []
    obs, _ = env.reset(seed=0)
    seen = [obs]
    for _ in range(300):
        action = env.action_space.sample()
        nxt, r, term, trunc, _ = env.step(action)
        buffer.add(obs, np.asarray(action), float(r), nxt, term, trunc)
        seen.append(nxt)
        obs = nxt
        if term or trunc:
            episodes.append(np.stack(seen))
            obs, _ = env.reset()
            seen = [obs]
    episodes.append(np.stack(seen))
    batch = buffer.sample(200)
    for b in range(200):
        m = int(batch.mask[b].sum())
        window = batch.obs[b, :m].numpy()
        following = batch.next_obs[b, m - 1].numpy()
        found = False
        for ep in episodes:
            for t in range(len(ep) - m):
                if np.array_equal(ep[t:t + m], window) and np.array_equal(ep[t + m], following):
                    found = True
                    break
            if found:
                break
        assert found, f"window {b} is no run of one episode"


def test_stored_states_come_with_the_window_start() -> None:
    buffer = SequenceReplayBuffer(100, (2,), (1,), seq_len=L, seed=0, state_size=3)
    for t in range(20):
        buffer.note_state(torch.full((3,), float(t)))
        buffer.add(np.array([0, t], np.float32), np.array([0.0]), 0.0,
                   np.array([0, t + 1], np.float32), False)
    batch = buffer.sample(32)
    assert batch.state is not None
    torch.testing.assert_close(batch.state, batch.indices.float().unsqueeze(1).expand(32, 3))
    other = SequenceReplayBuffer(100, (2,), (1,), seq_len=L, seed=5, state_size=3)
    other.load_state_dict(buffer.state_dict())
    torch.testing.assert_close(other.states, buffer.states)
    with pytest.raises(RuntimeError, match="note_state"):
        buffer.add(np.zeros(2, np.float32), np.array([0.0]), 0.0, np.zeros(2, np.float32),
                   False)


def test_atari_windows_store_each_frame_once_and_follow_the_frames() -> None:
    """Single-frame observations (FlickeringPong's shape) in the frame store: windows are
    consecutive frames of one episode, stop in front of an episode's final-frame slot, and
    the storage holds one frame per step."""
    buffer = FrameSequenceReplayBuffer(200, (1, 4, 4), seq_len=L, seed=0)

    def frame(ep: int, t: int) -> np.ndarray:
        return np.full((1, 4, 4), 10 * ep + t, np.uint8)

    for ep, n in enumerate([6, 3, 9, 2]):
        for t in range(n):
            buffer.add(frame(ep, t), np.int64(0), 1.0, frame(ep, t + 1), t == n - 1)
    assert buffer.steps.frames.shape[0] == 200 and buffer.steps.frames.shape[1:] == (4, 4)
    batch = buffer.sample(256)
    assert batch.obs.shape == (256, L, 1, 4, 4)
    for b in range(256):
        m = int(batch.mask[b].sum())
        assert m >= 1 and bool(batch.mask[b, :m].all()) and not bool(batch.mask[b, m:].any())
        values = batch.obs[b, :m, 0, 0, 0].long()
        ep, t0 = divmod(int(values[0]), 10)
        assert values.tolist() == [10 * ep + t0 + k for k in range(m)]
        assert int(batch.next_obs[b, m - 1, 0, 0, 0]) == 10 * ep + t0 + m
        if m < L:  # stopped at the episode's end (its final frame), not before
            assert t0 + m == [6, 3, 9, 2][ep]
