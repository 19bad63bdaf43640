"""DRQN's paper updates against hand computations: window targets, the masked loss, burn-in,
the recurrent state in acting, and the stored state of R2D2."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import Tensor

from drlzoo.agents.common import adam
from drlzoo.agents.drqn import DRQN, window_targets
from drlzoo.buffers.sequence import SequenceBatch
from tests.conftest import train_config

OBS = gym.spaces.Box(-1, 1, (2,), np.float32)


def agent(*overrides: str) -> DRQN:
    tc = train_config("algo=drqn", "env=CartPoleNoVel", "algo.hidden_sizes=[8]",
                      "algo.recurrent_hidden=6", "algo.seq_len=3", *overrides)
    return DRQN(tc.algo, OBS, gym.spaces.Discrete(3), torch.device("cpu"), seed=0)


def window(b: int = 4, steps: int = 3, **kw: Tensor) -> SequenceBatch:
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(b, steps + 1, 2, generator=g)
    fields = dict(obs=obs[:, :-1], action=torch.randint(3, (b, steps), generator=g),
                  reward=torch.randn(b, steps, generator=g), next_obs=obs[:, 1:],
                  terminated=torch.zeros(b, steps), discount=torch.full((b, steps), 0.99),
                  mask=torch.ones(b, steps), weights=torch.ones(b), indices=torch.arange(b))
    fields.update(kw)
    return SequenceBatch(**fields)  # type: ignore[arg-type]


def test_one_step_targets_of_a_3_step_window_by_hand() -> None:
    """Window 1 terminates at its 2nd step, so its 3rd step (the next episode) is masked."""
    r = torch.tensor([[1.0, 2.0, 3.0], [0.5, -1.0, 4.0]])
    term = torch.tensor([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mask = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    v = torch.tensor([[10.0, 20.0, 30.0], [5.0, 6.0, 7.0]])  # Q_t(o'_k, a*_k)
    y = window_targets(r, term, mask, v, gamma=0.9, n=1)
    expected = [[1 + 0.9 * 10, 2 + 0.9 * 20, 3 + 0.9 * 30], [0.5 + 0.9 * 5, -1.0, 0.0]]
    torch.testing.assert_close(y, torch.tensor(expected))


def test_two_step_targets_stop_at_termination_and_at_the_window_end() -> None:
    r = torch.tensor([[1.0, 2.0, 3.0], [0.5, -1.0, 4.0]])
    term = torch.tensor([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mask = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    v = torch.tensor([[10.0, 20.0, 30.0], [5.0, 6.0, 7.0]])
    y = window_targets(r, term, mask, v, gamma=0.9, n=2)
    expected = [
        # k=0: r0 + g r1 + g^2 v1;  k=1: r1 + g r2 + g^2 v2;  k=2: the window ends: r2 + g v2
        [1 + 0.9 * 2 + 0.81 * 20, 2 + 0.9 * 3 + 0.81 * 30, 3 + 0.9 * 30],
        # k=0: r0 + g r1, no bootstrap (terminated at 1);  k=1: r1 (terminal);  k=2: masked
        [0.5 + 0.9 * -1.0, -1.0, 0.0],
    ]
    torch.testing.assert_close(y, torch.tensor(expected))


class FixedQ(torch.nn.Module):
    """A "recurrent" network whose Q-values are a fixed table per step of the unroll."""

    def __init__(self, q: Tensor) -> None:
        super().__init__()
        self.q = q
        self.w = torch.nn.Parameter(torch.ones(()))

    def forward(self, obs: Tensor, state: object = None) -> tuple[Tensor, None]:
        return self.w * self.q[: obs.shape[0], : obs.shape[1]], None


@pytest.mark.parametrize("double", [False, True])
def test_the_loss_against_a_hand_computed_3_step_window(double: bool) -> None:
    a = agent(f"algo.double={str(double).lower()}", "algo.gamma=0.5", "algo.huber=false")
    # Unrolls over [o_0, o'_0, o'_1, o'_2]: 4 steps, 2 actions.
    online = torch.tensor([[[1.0, 2.0], [3.0, 0.0], [0.0, 5.0], [2.0, 1.0]]])
    target = torch.tensor([[[9.0, 9.0], [1.0, 4.0], [6.0, 2.0], [3.0, 8.0]]])
    a.q, a.q_target = FixedQ(online), FixedQ(target)  # type: ignore[assignment]
    a.optimizer = adam(a.q.parameters(), lr=0.0)  # frozen: lr 0
    batch = window(1, 3, action=torch.tensor([[1, 0, 1]]), reward=torch.tensor([[1.0, 2.0, 3.0]]),
                   terminated=torch.tensor([[0.0, 0.0, 1.0]]))
    metrics = a.update(batch)
    # a* for o'_0..o'_2: DQN takes the target's argmax (1, 0, 1), Double the online
    # network's outputs at unroll steps 1..3 (0, 1, 0).
    nxt = [4.0, 6.0, 8.0] if not double else [1.0, 2.0, 3.0]
    y = [1 + 0.5 * nxt[0], 2 + 0.5 * nxt[1], 3.0]  # the 3rd step terminated
    q = [2.0, 3.0, 5.0]  # Q(o_k, a_k) from the online unroll's steps 0..2
    expected = sum((qi - yi) ** 2 for qi, yi in zip(q, y, strict=True)) / 3
    assert float(metrics["critic"]) == pytest.approx(expected)


def test_masked_steps_carry_no_loss_even_when_not_finite() -> None:
    a = agent()
    base = window(mask=torch.tensor([[1.0, 1.0, 0.0]] * 4))
    a.optimizer = adam(a.q.parameters(), lr=0.0)  # frozen: lr 0
    loss = float(a.update(base)["critic"])
    poisoned = window(mask=base.mask, reward=base.reward.clone())
    poisoned.reward[:, 2] = float("nan")  # a masked step's reward is never read
    assert float(a.update(poisoned)["critic"]) == pytest.approx(loss)


def grads(a: DRQN, batch: SequenceBatch) -> list[Tensor]:
    a.optimizer = adam(a.q.parameters(), lr=0.0)  # frozen: lr 0
    a.update(batch)
    return [p.grad.clone() for p in a.q.parameters() if p.grad is not None]


def test_burn_in_steps_carry_no_loss() -> None:
    """Rewards, actions and terminations of the burn-in steps change nothing; their
    observations still do (they warm the state up)."""
    a = agent("algo.seq_len=4", "algo.burn_in=2")
    base = window(2, 4)
    other = window(2, 4, reward=base.reward.clone(), action=base.action.clone(),
                   terminated=base.terminated.clone())
    other.reward[:, :2] += 100.0
    other.action[:, :2] = (other.action[:, :2] + 1) % 3
    other.terminated[:, :2] = 1.0
    for g0, g1 in zip(grads(a, base), grads(a, other), strict=True):
        torch.testing.assert_close(g0, g1)
    moved = window(2, 4, obs=base.obs.clone())
    moved.obs[:, 0] += 1.0
    assert any(not torch.allclose(g0, g1)
               for g0, g1 in zip(grads(a, base), grads(a, moved), strict=True))


def test_burn_in_must_leave_a_step_with_loss() -> None:
    from drlzoo.errors import ConfigError

    with pytest.raises(ConfigError, match=r"algo.burn_in=3 must be < algo.seq_len=3"):
        train_config("algo=drqn", "env=CartPoleNoVel", "algo.seq_len=3", "algo.burn_in=3")


def test_acting_carries_the_state_and_reset_zeroes_it() -> None:
    a = agent()
    o1, o2 = torch.tensor([[0.5, -0.3]]), torch.tensor([[0.1, 0.9]])
    fresh = a.q(o2.unsqueeze(1))[0][:, 0]
    a.act(o1, deterministic=True)
    after_o1 = a.q(o2.unsqueeze(1), a.states[True])[0][:, 0]
    assert not torch.allclose(fresh, after_o1)  # memory: o1 changes what o2 means
    a.reset(evaluation=True)
    assert a.states[True] is None
    # After the reset, acting on o2 is acting from the zero state again.
    a.act(o2, deterministic=True)
    state = a.states[True]
    assert isinstance(state, tuple)
    _, expected = a.q(o2.unsqueeze(1))
    torch.testing.assert_close(state[0], expected[0])


def test_training_and_evaluation_streams_keep_separate_states() -> None:
    a = agent()
    a.act(torch.tensor([[0.5, -0.3]]))  # a training step
    train_state = a.acting_state().clone()
    assert bool(train_state.abs().sum() > 0)
    a.reset(evaluation=True)
    a.act(torch.tensor([[0.9, 0.9]]), deterministic=True)  # an evaluation in between
    torch.testing.assert_close(a.acting_state(), train_state)
    a.reset(evaluation=False)
    assert bool((a.acting_state() == 0).all())


def test_the_stored_state_starts_the_unroll() -> None:
    a = agent("algo.stored_state=true")
    batch = window(2, 3)
    zero = window(2, 3, state=torch.zeros(2, 12))
    stored = window(2, 3, state=torch.randn(2, 12))
    g_zero, g_stored = grads(a, zero), grads(a, stored)
    assert any(not torch.allclose(x, y) for x, y in zip(g_zero, g_stored, strict=True))
    a2 = agent()  # the zero-state scheme (same weights): no stored state needed
    a2.q.load_state_dict(a.q.state_dict())
    a2.q_target.load_state_dict(a.q_target.state_dict())
    g_none = grads(a2, batch)
    for x, y in zip(g_zero, g_none, strict=True):
        torch.testing.assert_close(x, y)


def test_acting_state_round_trips_through_the_flat_form() -> None:
    for cell in ("lstm", "gru"):
        a = agent(f"algo.cell={cell}")
        a.act(torch.tensor([[0.2, 0.1]]))
        flat = a.acting_state()
        assert flat.shape == ((12,) if cell == "lstm" else (6,))
        back = a.unflatten_state(flat.unsqueeze(0))
        state = a.states[False]
        assert state is not None
        if isinstance(state, tuple):
            assert isinstance(back, tuple)
            for x, y in zip(back, state, strict=True):
                torch.testing.assert_close(x, y)
        else:
            torch.testing.assert_close(back, state)


@pytest.mark.parametrize("algo", ["drqn", "dqn"])
def test_observation_statistics_follow_training_acts_only(algo: str) -> None:
    """``algo.normalize_obs``: training-stream acts update the running statistics,
    evaluation acts (deterministic) leave them frozen, and checkpoints carry them."""
    from drlzoo.agents.dqn import DQN

    tc = train_config(f"algo={algo}", "env=CartPoleNoVel", "algo.normalize_obs=true",
                      "algo.hidden_sizes=[8]")
    make = DRQN if algo == "drqn" else DQN
    a = make(tc.algo, OBS, gym.spaces.Discrete(2), torch.device("cpu"), seed=0)
    assert a.obs_norm is not None
    for x in ([1.0, 0.1], [3.0, -0.1], [2.0, 0.0]):
        a.act(torch.tensor([x]))
    torch.testing.assert_close(a.obs_norm.rms.mean, torch.tensor([2.0, 0.0], dtype=torch.float64),
                               atol=1e-3, rtol=0)
    before = a.obs_norm.rms.mean.clone()
    a.act(torch.tensor([[100.0, 100.0]]), deterministic=True)
    torch.testing.assert_close(a.obs_norm.rms.mean, before)
    twin = make(tc.algo, OBS, gym.spaces.Discrete(2), torch.device("cpu"), seed=1)
    twin.load_state_dict(a.state_dict())
    assert twin.obs_norm is not None
    torch.testing.assert_close(twin.obs_norm.rms.var, a.obs_norm.rms.var)


def test_normalize_obs_is_refused_for_frames() -> None:
    from drlzoo.errors import ConfigError

    tc = train_config("algo=drqn", "env=CartPoleNoVel", "algo.normalize_obs=true")
    frames = gym.spaces.Box(0, 255, (1, 84, 84), np.uint8)
    with pytest.raises(ConfigError, match=r"algo\.normalize_obs=true needs vector observations"):
        DRQN(tc.algo, frames, gym.spaces.Discrete(6), torch.device("cpu"), seed=0)
