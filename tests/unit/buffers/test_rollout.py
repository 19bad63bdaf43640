"""Rollout storage and GAE(λ) against brute-force computations straight from the definition,
and end to end against the real transitions of a Gymnasium vector env with time limits."""

from __future__ import annotations

import functools
import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from drlzoo.buffers.rollout import RolloutBuffer, gae


def brute_force_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    gamma: float,
    lam: float,
) -> np.ndarray:
    """A_t = Σ_j (γλ)^j δ_{t+j} by an explicit double loop per env, the sum stopping after the
    step that ends the episode (terminated or truncated) or at the end of the data."""
    T, N = rewards.shape
    adv = np.zeros((T, N))
    for n in range(N):
        for t in range(T):
            total = 0.0
            for j in range(T - t):
                k = t + j
                boot = 0.0 if terminated[k, n] else gamma * next_values[k, n]
                delta = rewards[k, n] + boot - values[k, n]
                total += (gamma * lam) ** j * delta
                if terminated[k, n] or truncated[k, n]:
                    break
            adv[t, n] = total
    return adv


def brute_force_returns(
    rewards: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    gamma: float,
) -> np.ndarray:
    """The n-step return from each step: Σ_k γ^k r_{t+k} up to the episode's end or the end
    of the data, plus γ^m V of the observation it stops at (none after a termination)."""
    T, N = rewards.shape
    ret = np.zeros((T, N))
    for n in range(N):
        for t in range(T):
            total = 0.0
            for k in range(t, T):
                total += gamma ** (k - t) * rewards[k, n]
                if terminated[k, n]:
                    break
                if truncated[k, n] or k == T - 1:
                    total += gamma ** (k - t + 1) * next_values[k, n]
                    break
            ret[t, n] = total
    return ret


def random_episode_data(seed: int, T: int = 16, N: int = 4) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    rewards = rng.normal(size=(T, N))
    values = rng.normal(size=(T, N))
    next_values = rng.normal(size=(T, N))
    u = rng.random((T, N))
    terminated = u < 0.12
    truncated = (u >= 0.12) & (u < 0.24)
    assert terminated.any() and truncated.any()
    # A next value after a termination must be ignored: NaN proves it is never read.
    next_values[terminated] = np.nan
    return rewards, values, next_values, terminated, truncated


def as_t(*arrays: np.ndarray) -> list[torch.Tensor]:
    return [
        torch.as_tensor(a, dtype=torch.float64 if a.dtype != bool else torch.bool) for a in arrays
    ]


@pytest.mark.parametrize(
    ("gamma", "lam"), [(0.99, 0.95), (0.9, 0.0), (0.9, 1.0), (1.0, 0.5), (0.5, 0.8)]
)
def test_gae_matches_brute_force_with_terminations_and_truncations(
    gamma: float, lam: float
) -> None:
    r, v, nv, term, trunc = random_episode_data(seed=int(100 * gamma + 10 * lam))
    expected = brute_force_gae(r, v, nv, term, trunc, gamma, lam)
    rt, vt, nvt, termt, trunct = as_t(r, v, nv, term, trunc)
    got = gae(rt, vt, nvt, termt, termt | trunct, gamma, lam)
    assert not torch.isnan(got).any()
    np.testing.assert_allclose(got.numpy(), expected, rtol=1e-10, atol=1e-10)


def test_lambda_zero_is_the_one_step_td_error() -> None:
    r, v, nv, term, trunc = random_episode_data(seed=1)
    rt, vt, nvt, termt, trunct = as_t(r, v, nv, term, trunc)
    got = gae(rt, vt, nvt, termt, termt | trunct, 0.9, 0.0)
    td = r + 0.9 * np.where(term, 0.0, nv) - v
    np.testing.assert_allclose(got.numpy(), td, rtol=1e-12)


@pytest.mark.parametrize("gamma", [0.9, 0.99, 1.0])
def test_lambda_one_is_the_bootstrapped_n_step_return(gamma: float) -> None:
    r, v, nv, term, trunc = random_episode_data(seed=2)
    # Consistent values, as a critic gives them: V(s_{t+1}) is the next step's V(s_t) inside an
    # episode (the telescoping that makes λ = 1 an n-step return needs it); a truncated step
    # keeps its own V(final obs), and the last step's next value is the bootstrap V(s_T).
    inside = ~(term | trunc)
    inside[-1] = False
    nv[:-1][inside[:-1]] = v[1:][inside[:-1]]
    rt, vt, nvt, termt, trunct = as_t(r, v, nv, term, trunc)
    got = gae(rt, vt, nvt, termt, termt | trunct, gamma, 1.0) + vt
    np.testing.assert_allclose(
        got.numpy(), brute_force_returns(r, nv, term, trunc, gamma), rtol=1e-10, atol=1e-10
    )


def test_gae_rejects_mismatched_shapes() -> None:
    x = torch.zeros(4, 2)
    with pytest.raises(ValueError, match="next_values"):
        gae(x, x, torch.zeros(4, 3), x.bool(), x.bool(), 0.9, 0.9)


def test_truncation_bootstraps_from_the_final_value_termination_does_not() -> None:
    # Hand-computed, λ = 1, γ = 0.5, rewards 1, V(s_t) = 2, 3, 4, V(s_T) = 5.
    # env 0 is truncated at t = 1 with V(final obs) = 10: R_1 = 1 + 0.5 * 10 = 6, R_0 = 4.
    # env 1 terminates at t = 1: R_1 = 1, R_0 = 1.5. Both restart at t = 2: R_2 = 3.5.
    buf = RolloutBuffer(3, 2, (1,), autoreset_mode=AutoresetMode.SAME_STEP)
    for t in range(3):
        buf.add(
            obs=np.zeros((2, 1)),
            actions=np.zeros(2),
            log_probs=np.zeros(2),
            rewards=np.ones(2),
            values=np.full(2, 2.0 + t),
            terminated=np.array([False, t == 1]),
            truncated=np.array([t == 1, False]),
            final_values=np.array([10.0 if t == 1 else -99.0, -99.0]),  # -99: must be ignored
        )
    buf.compute_returns_and_advantages(torch.tensor([5.0, 5.0]), gamma=0.5, gae_lambda=1.0)
    expected = torch.tensor([[4.0, 1.5], [6.0, 1.0], [3.5, 3.5]])
    torch.testing.assert_close(buf.returns, expected)
    torch.testing.assert_close(buf.advantages, expected - buf.values)
    batch = buf.get()
    torch.testing.assert_close(batch.returns, batch.advantages + batch.values)
    torch.testing.assert_close(batch.returns, expected.reshape(-1))  # time-major


def test_buffer_uses_next_stored_value_final_values_and_last_values() -> None:
    T, N, gamma, lam = 12, 3, 0.97, 0.9
    r, v, _, term, trunc = random_episode_data(seed=3, T=T, N=N)
    final = np.random.default_rng(4).normal(size=(T, N))
    last = np.array([0.3, -1.2, 2.0])
    buf = RolloutBuffer(T, N, (2,), autoreset_mode="SameStep")
    for t in range(T):
        buf.add(np.zeros((N, 2)), np.zeros(N), np.zeros(N), r[t], v[t], term[t], trunc[t], final[t])
    buf.compute_returns_and_advantages(torch.as_tensor(last), gamma, lam)
    next_values = np.concatenate([v[1:], last[None]])
    next_values = np.where(trunc, final, next_values)
    expected = brute_force_gae(r, v, next_values, term, trunc, gamma, lam)
    np.testing.assert_allclose(buf.advantages.numpy(), expected, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(buf.returns, buf.advantages + buf.values)


def test_same_step_mode_requires_final_values_on_truncation() -> None:
    buf = RolloutBuffer(2, 2, (1,), autoreset_mode=AutoresetMode.SAME_STEP)
    with pytest.raises(ValueError, match="final_values"):
        buf.add(
            np.zeros((2, 1)),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.array([False, False]),
            np.array([False, True]),
        )


# --- end to end with a real vector env ------------------------------------------------------


class Recorder(gym.Wrapper):
    """Logs what the wrapped env really did: every transition and every reset."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.events: list[str] = []
        self.transitions: list[dict[str, Any]] = []
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs.copy()
        self.events.append("reset")
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, r, term, trunc, info = self.env.step(action)
        self.transitions.append(
            dict(
                obs=self._obs,
                action=int(action),
                reward=float(r),
                next_obs=obs.copy(),
                terminated=term,
                truncated=trunc,
            )
        )
        self._obs = obs.copy()
        self.events.append("step")
        return obs, r, term, trunc, info

    def clear(self) -> None:
        self.events.clear()
        self.transitions.clear()


def recorded_cartpole(max_episode_steps: int) -> Recorder:
    return Recorder(gym.make("CartPole-v1", max_episode_steps=max_episode_steps))


def fake_value(obs: np.ndarray) -> np.ndarray:
    return obs.astype(np.float64).sum(-1).astype(np.float32)


LIMITS = (7, 7, 12, 500)  # 7: truncated every 7 steps; 500: only terminations


def brute_force_from_transitions(trs: list[dict[str, Any]], gamma: float, lam: float) -> np.ndarray:
    """GAE from one env's recorded real transitions, with V = fake_value: the bootstrap of a
    truncated step is V of the env's own final observation."""
    adv = []
    for t in range(len(trs)):
        total = 0.0
        for j, tr in enumerate(trs[t:]):
            boot = 0.0 if tr["terminated"] else gamma * float(fake_value(tr["next_obs"]))
            delta = tr["reward"] + boot - float(fake_value(tr["obs"]))
            total += (gamma * lam) ** j * delta
            if tr["terminated"] or tr["truncated"]:
                break
        adv.append(total)
    return np.array(adv)


# SAME_STEP always needs explicit final values; NEXT_STEP also works without them.
@pytest.mark.parametrize(
    ("mode", "explicit_final"),
    [
        (AutoresetMode.NEXT_STEP, True),
        (AutoresetMode.NEXT_STEP, False),
        (AutoresetMode.SAME_STEP, True),
    ],
)
@pytest.mark.parametrize("lam", [0.0, 0.95, 1.0])
def test_end_to_end_with_sync_vector_env(
    mode: AutoresetMode, explicit_final: bool, lam: float
) -> None:
    T, N, gamma = 23, len(LIMITS), 0.9
    envs = SyncVectorEnv(
        [functools.partial(recorded_cartpole, k) for k in LIMITS],
        autoreset_mode=mode,
    )
    recorders: list[Recorder] = list(envs.envs)  # type: ignore[arg-type]
    buf = RolloutBuffer(
        T, N, (4,), (), action_dtype=torch.int64, autoreset_mode=envs.metadata["autoreset_mode"]
    )
    obs, _ = envs.reset(seed=0)
    envs.action_space.seed(0)
    saw_term = saw_trunc = False
    for rollout in range(2):
        buf.reset()
        for rec in recorders:
            rec.clear()
        for _ in range(T):
            actions = envs.action_space.sample()
            values = fake_value(obs)
            next_obs, rewards, term, trunc, infos = envs.step(actions)
            final_values = None
            if explicit_final:
                if mode == AutoresetMode.NEXT_STEP:
                    final_values = fake_value(next_obs)  # the final obs itself is returned
                else:
                    final_values = np.zeros(N, dtype=np.float32)
                    for j in np.flatnonzero(trunc):
                        final_values[j] = fake_value(infos["final_obs"][j])
            buf.add(
                obs, actions, np.full(N, math.log(0.5)), rewards, values, term, trunc, final_values
            )
            obs = next_obs
        buf.compute_returns_and_advantages(fake_value(obs), gamma, lam)
        saw_term |= bool(buf.terminated.any())
        saw_trunc |= bool(buf.truncated.any())

        for i, rec in enumerate(recorders):
            if mode == AutoresetMode.NEXT_STEP:
                # One env call per vector step; a reset call is the autoreset step.
                assert len(rec.events) == T
                expected_valid = [e == "step" for e in rec.events]
            else:
                expected_valid = [True] * T
            assert buf.valid[:, i].tolist() == expected_valid
            trs = rec.transitions
            m = buf.valid[:, i]
            assert len(trs) == int(m.sum())
            np.testing.assert_array_equal(buf.obs[m, i].numpy(), np.stack([x["obs"] for x in trs]))
            assert buf.actions[m, i].tolist() == [x["action"] for x in trs]
            assert buf.rewards[m, i].tolist() == [x["reward"] for x in trs]
            assert buf.terminated[m, i].tolist() == [x["terminated"] for x in trs]
            assert buf.truncated[m, i].tolist() == [x["truncated"] for x in trs]
            np.testing.assert_allclose(
                buf.advantages[m, i].numpy(),
                brute_force_from_transitions(trs, gamma, lam),
                rtol=1e-4,
                atol=1e-4,
            )
            # Autoreset slots carry nothing.
            assert torch.all(buf.advantages[~m, i] == 0)
            torch.testing.assert_close(buf.returns[~m, i], buf.values[~m, i])
            if lam == 0.0:  # explicit: a truncated step's target is r + γ V(env's final obs)
                for k, x in enumerate(trs):
                    if x["truncated"] and not x["terminated"]:
                        want = x["reward"] + gamma * float(fake_value(x["next_obs"]))
                        got = float(buf.returns[m, i][k])
                        assert got == pytest.approx(want, abs=1e-5)
                        if k + 1 < len(trs):  # ...not from the reset obs that follows it
                            reset_v = float(fake_value(trs[k + 1]["obs"]))
                            assert got != pytest.approx(x["reward"] + gamma * reset_v, abs=1e-6)

        # The limit-7 envs end a rollout of 23 steps truncated (t = 6, 14, 22 under NEXT_STEP:
        # 7 real steps + 1 autoreset step per episode), so rollout 2 must open with an
        # autoreset slot carried over from rollout 1.
        if mode == AutoresetMode.NEXT_STEP:
            if rollout == 0:
                assert bool(buf.truncated[T - 1, 0]) and bool(buf.truncated[T - 1, 1])
            else:
                assert not bool(buf.valid[0, 0]) and not bool(buf.valid[0, 1])

        batch = buf.get()
        assert len(batch) == buf.num_valid == sum(len(r.transitions) for r in recorders)
        torch.testing.assert_close(batch.returns, batch.advantages + batch.values)
        assert torch.all(batch.old_log_probs == math.log(0.5))
    assert saw_term and saw_trunc
    envs.close()


# --- minibatches, A3C-style use, errors -----------------------------------------------------


def filled_buffer_with_autoresets(T: int = 10, N: int = 3) -> RolloutBuffer:
    """obs = slot id t * N + n; env 1 ends at t = 2 and env 2 at t = 5 (NEXT_STEP), so the
    slots (3, 1) and (6, 2) are autoreset steps."""
    buf = RolloutBuffer(T, N, (1,), (2,))
    rng = np.random.default_rng(5)
    for t in range(T):
        ids = np.arange(t * N, (t + 1) * N, dtype=np.float32)
        buf.add(
            ids[:, None],
            np.stack([ids, -ids], 1),
            rng.normal(size=N),
            rng.normal(size=N),
            rng.normal(size=N),
            np.array([False, t == 2, False]),
            np.array([False, False, t == 5]),
        )
    buf.compute_returns_and_advantages(np.zeros(N), 0.99, 0.95)
    return buf


def test_minibatches_cover_every_valid_sample_once_and_are_reproducible() -> None:
    buf = filled_buffer_with_autoresets()
    assert buf.num_valid == 30 - 2
    invalid = {3 * 3 + 1, 6 * 3 + 2}
    valid_ids = sorted(set(range(30)) - invalid)

    def epoch(seed: int) -> list[list[int]]:
        g = torch.Generator().manual_seed(seed)
        out = []
        for mb in buf.minibatches(8, g):
            ids = mb.obs[:, 0].long()
            # every field of a row belongs to the same slot
            t, n = ids // 3, ids % 3
            torch.testing.assert_close(mb.actions[:, 1], -mb.obs[:, 0])
            torch.testing.assert_close(mb.advantages, buf.advantages[t, n])
            torch.testing.assert_close(mb.returns, buf.returns[t, n])
            torch.testing.assert_close(mb.old_log_probs, buf.log_probs[t, n])
            torch.testing.assert_close(mb.values, buf.values[t, n])
            out.append(ids.tolist())
        return out

    a = epoch(0)
    assert [len(x) for x in a] == [8, 8, 8, 4]
    assert sorted(i for mb in a for i in mb) == valid_ids
    assert epoch(0) == a  # same seed, same order
    assert epoch(1) != a
    assert buf.get().obs[:, 0].long().tolist() == valid_ids  # get(): time-major, in order


def test_a3c_single_env_unbatched_inputs_and_partial_rollout() -> None:
    # An A3C worker (num_envs=1, a plain gym.Env it resets itself) stops at the episode's end.
    buf = RolloutBuffer(5, 1, (4,), (), action_dtype=torch.int64, autoreset_mode="Disabled")
    env = gym.make("CartPole-v1", max_episode_steps=3)
    obs, _ = env.reset(seed=1)
    gamma, rewards_seen = 0.9, []
    while True:
        action = int(env.action_space.sample())
        value = torch.tensor([[float(fake_value(obs))]], requires_grad=True)  # (1, 1) head
        next_obs, r, term, trunc, _ = env.step(action)
        final = float(fake_value(next_obs)) if trunc else None
        buf.add(obs, action, -0.7, float(r), value, term, trunc, final)
        rewards_seen.append(float(r))
        obs = next_obs
        if term or trunc:
            break
    assert len(buf) == 3 and not buf.full and bool(buf.truncated[2, 0])
    assert not buf.values.requires_grad  # stored detached from the critic's graph
    # The episode was cut by the time limit: bootstrap from V(final obs); last_values unused.
    buf.compute_returns_and_advantages(float("nan"), gamma, 1.0)
    boot = float(fake_value(obs))
    expected = [
        sum(gamma**k * x for k, x in enumerate(rewards_seen[t:])) + gamma ** (3 - t) * boot
        for t in range(3)
    ]
    np.testing.assert_allclose(buf.get().returns.numpy(), expected, rtol=1e-5)
    assert len(buf.get()) == 3  # only the stored steps, not the 5 preallocated


def test_errors() -> None:
    buf = RolloutBuffer(1, 2, (3,))
    with pytest.raises(ValueError, match="obs"):  # same size, wrong shape: not reshaped
        buf.add(
            np.zeros((3, 2)),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2, bool),
            np.zeros(2, bool),
        )
    with pytest.raises(ValueError, match="rewards"):
        buf.add(
            np.zeros((2, 3)),
            np.zeros(2),
            np.zeros(2),
            np.zeros(3),
            np.zeros(2),
            np.zeros(2, bool),
            np.zeros(2, bool),
        )
    buf.reset()
    buf.add(
        np.zeros((2, 3)),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2, bool),
        np.zeros(2, bool),
    )
    with pytest.raises(RuntimeError, match="compute_returns"):
        buf.get()
    with pytest.raises(RuntimeError, match="full"):
        buf.add(
            np.zeros((2, 3)),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2, bool),
            np.zeros(2, bool),
        )


def test_reset_with_fresh_episodes_forgets_pending_autoresets() -> None:
    buf = RolloutBuffer(1, 1, (1,))
    buf.add(np.zeros(1), 0.0, 0.0, 1.0, 0.0, True, False)
    buf.reset()
    buf.add(np.zeros(1), 0.0, 0.0, 0.0, 0.0, False, False)
    assert not bool(buf.valid[0, 0])  # the autoreset step after the termination
    buf.reset()
    buf.add(np.zeros(1), 0.0, 0.0, 1.0, 0.0, True, False)
    buf.reset(fresh_episodes=True)  # the loop called envs.reset() itself
    buf.add(np.zeros(1), 0.0, 0.0, 1.0, 0.0, False, False)
    assert bool(buf.valid[0, 0])


@pytest.mark.parametrize(("obs_dtype", "action_dtype"), [
    (torch.float32, torch.float32), (torch.uint8, torch.int64), (torch.float32, torch.int64)])
def test_cpu_writes_through_numpy_store_the_bits_tensor_copies_store(
        obs_dtype: torch.dtype, action_dtype: torch.dtype) -> None:
    """On the CPU ``add`` writes obs, actions and log-probs through NumPy views (a speed
    lever); the stored bits must be those of the ``Tensor.copy_`` writes it replaced, also
    for the casts (float64 arrays and tensors to float32, int64 actions into a float
    store) and for one unbatched env's inputs."""
    rng = np.random.default_rng(0)
    for n_envs in (3, 1):
        obs_shape = (4, 3) if obs_dtype == torch.uint8 else (5,)
        action_shape = () if action_dtype == torch.int64 else (2,)
        bufs = [RolloutBuffer(6, n_envs, obs_shape, action_shape, obs_dtype=obs_dtype,
                              action_dtype=action_dtype, autoreset_mode=AutoresetMode.SAME_STEP)
                for _ in range(2)]
        fast, ref = bufs
        assert fast._views is not None
        ref._views = None  # the tensor path (the one a CUDA rollout takes)
        for i in range(6):
            shape = (n_envs, *obs_shape) if n_envs > 1 or i % 2 else obs_shape
            obs: object = (rng.integers(0, 256, shape).astype(np.uint8)
                           if obs_dtype == torch.uint8 else rng.standard_normal(shape) * 1e3)
            if i % 3 == 0:
                obs = torch.as_tensor(obs)
            actions = (torch.as_tensor(rng.integers(0, 4, (n_envs, *action_shape)))
                       if action_dtype == torch.int64
                       else torch.as_tensor(rng.standard_normal((n_envs, 2)) / 7))
            log_probs = torch.as_tensor(rng.standard_normal(n_envs) / 3)
            for buf in bufs:
                buf.add(obs, actions, log_probs, rng.standard_normal(n_envs) * 0,
                        None, np.zeros(n_envs, bool), np.zeros(n_envs, bool))
        for name in ("obs", "actions", "log_probs"):
            a, b = getattr(fast, name), getattr(ref, name)
            assert a.dtype == b.dtype and a.numpy().tobytes() == b.numpy().tobytes(), name


def test_the_numpy_writes_keep_the_shape_check() -> None:
    buf = RolloutBuffer(4, 2, (3, 5), autoreset_mode=AutoresetMode.SAME_STEP)
    with pytest.raises(ValueError, match=r"obs: expected shape \(2, 3, 5\), got \(2, 5, 3\)"):
        buf.add(np.zeros((2, 5, 3)), np.zeros(2), np.zeros(2), np.zeros(2), None,
                np.zeros(2, bool), np.zeros(2, bool))


@pytest.mark.parametrize("shape", [(7,), (40, 3), (5, 2, 2)])
def test_gae_numpy_recursion_is_the_torch_recursion_bit_for_bit(shape: tuple[int, ...]) -> None:
    """On the CPU ``gae`` runs its backward recursion in NumPy (a speed lever); the bits
    must be those of the torch recursion it replaced (the one a CUDA rollout runs)."""
    from drlzoo.buffers.rollout import _backward_recursion_numpy, _backward_recursion_torch

    g = torch.Generator().manual_seed(0)
    deltas = torch.randn(shape, generator=g) * 1e2
    carry = (torch.rand(shape, generator=g) > 0.1).float() * (0.99 * 0.95)
    a, b = _backward_recursion_numpy(deltas, carry), _backward_recursion_torch(deltas, carry)
    assert a.dtype == b.dtype == torch.float32 and a.shape == b.shape
    assert a.numpy().tobytes() == b.numpy().tobytes()
