"""Per-algorithm validation (each config dataclass's ``check()``): a value the algorithm
cannot run with fails before training, with one ConfigError naming the key. Before these
checks, ``policy_delay=0`` and ``train_freq=0`` crashed after the warm-up (a modulo by
zero), ``tau`` outside (0, 1] diverged or froze the targets, and a negative ``noise_clip``
silently flipped the clamp's bounds and biased every TD3 target."""

from __future__ import annotations

import pytest

from drlzoo.errors import ConfigError
from tests.conftest import train_config

TD3 = ["algo=td3", "env=Pendulum"]
DQN = ["algo=dqn", "env=CartPole"]
A2C = ["algo=a2c", "env=CartPole"]
TRPO = ["algo=trpo", "env=CartPole"]
A3C = ["algo=a3c", "env=CartPole"]
A3C_RAY = [*A3C, "algo.backend=ray"]
DDPG = ["algo=ddpg", "env=Pendulum"]
SAC = ["algo=sac", "env=Pendulum"]
DRQN = ["algo=drqn", "env=CartPoleNoVel"]
NAF = ["algo=naf", "env=Pendulum"]
NAF_IM = [*NAF, "algo.imagination=true"]  # imagination rollouts: their keys are checked
WHEN = "when algo.imagination=true, got"

BAD = [
    (TD3, "algo.policy_delay=0", "algo.policy_delay must be > 0, got 0"),
    (TD3, "algo.train_freq=0", "algo.train_freq must be > 0, got 0"),
    (TD3, "algo.tau=0", "algo.tau must be in (0, 1], got 0"),
    (TD3, "algo.tau=1.5", "algo.tau must be in (0, 1], got 1.5"),
    (TD3, "algo.noise_clip=-0.5", "algo.noise_clip must be >= 0, got -0.5"),
    (TD3, "algo.policy_noise=-0.1", "algo.policy_noise must be >= 0, got -0.1"),
    (TD3, "algo.batch_size=0", "algo.batch_size must be > 0, got 0"),
    (TD3, "algo.gradient_steps=0", "algo.gradient_steps must be > 0, got 0"),
    (TD3, "algo.buffer_size=0", "algo.buffer_size must be > 0, got 0"),
    (TD3, "algo.gamma=1.2", "algo.gamma must be in [0, 1], got 1.2"),
    (TD3, "algo.learning_starts=-1", "algo.learning_starts must be >= 0, got -1"),
    (TD3, "algo.hidden_sizes=[]", "algo.hidden_sizes must be a non-empty list"),
    (TD3, "algo.per_alpha=2", "algo.per_alpha must be in [0, 1], got 2"),
    (DQN, "algo.exploration_final_eps=1.5", "algo.exploration_final_eps must be in [0, 1]"),
    (DQN, "algo.exploration_fraction=-0.1", "algo.exploration_fraction must be in [0, 1]"),
    (DQN, "algo.target_update_interval=0", "algo.target_update_interval must be > 0"),
    (DQN, "algo.per_beta0=-1", "algo.per_beta0 must be in [0, 1], got -1"),
    (A2C, "algo.n_steps=0", "algo.n_steps must be > 0, got 0"),
    (A2C, "algo.num_envs=0", "algo.num_envs must be > 0, got 0"),
    (A2C, "algo.gae_lambda=1.5", "algo.gae_lambda must be in [0, 1], got 1.5"),
    (A2C, "algo.vector=threads", "algo.vector must be sync or async, got 'threads'"),
    (A2C, "algo.max_grad_norm=0", "algo.max_grad_norm must be > 0, got 0"),
    (A2C, "algo.rms_prop_alpha=1.5", "algo.rms_prop_alpha must be in [0, 1], got 1.5"),
    (A3C, "algo.workers=0", "algo.workers must be > 0, got 0"),
    (A3C, "algo.ray_address=auto", "algo.ray_address=auto applies to algo.backend=ray only"),
    (A3C_RAY, "algo.normalize_obs=true", "algo.normalize_obs is not supported by algo.backend=ray"),
    (A3C, "algo.backend=threads", "algo.backend must be one of processes, ray, got 'threads'"),
    (A3C, "algo.num_envs=2", "algo.num_envs must be 1 for algo=a3c, got 2"),
    (A3C, "algo.vector=async", "algo.vector does not apply to algo=a3c"),
    (A3C, "algo.normalize_reward=true", "algo.normalize_reward is not supported by algo=a3c"),
    (A3C, "algo.rms_prop_eps=0", "algo.rms_prop_eps must be > 0, got 0"),
    (TRPO, "algo.max_kl=0", "algo.max_kl must be > 0, got 0"),
    (TRPO, "algo.line_search_shrink=1", "algo.line_search_shrink must be in (0, 1), got 1"),
    (TRPO, "algo.vf_batch_size=0", "algo.vf_batch_size must be > 0, got 0"),
    (DDPG, "algo.noise=pink", "algo.noise must be 'ou' or 'gaussian', got 'pink'"),
    (DDPG, "algo.ou_theta=2", "algo.ou_theta must be in [0, 1], got 2"),
    (SAC, "algo.init_alpha=0", "algo.init_alpha must be > 0, got 0"),
    (SAC, "eval.epsilon=1.5", "eval.epsilon must be in [0, 1], got 1.5"),
    (DRQN, "algo.burn_in=10", "algo.burn_in=10 must be < algo.seq_len=10"),
    (DRQN, "algo.burn_in=-1", "algo.burn_in must be >= 0, got -1"),
    (DRQN, "algo.seq_len=0", "algo.seq_len must be > 0, got 0"),
    (DRQN, "algo.cell=rnn", "algo.cell must be one of lstm, gru, got 'rnn'"),
    (DRQN, "algo.prioritized=true", "not supported by algo=drqn"),
    (DRQN, "env.flicker=1.5", "env.flicker"),
    (NAF, "algo.noise=pink", "algo.noise must be 'ou' or 'gaussian', got 'pink'"),
    (NAF, "algo.ou_theta=2", "algo.ou_theta must be in [0, 1], got 2"),
    (NAF, "algo.noise_std=-0.1", "algo.noise_std must be >= 0, got -0.1"),
    (NAF, "algo.lr=0", "algo.lr must be > 0, got 0"),
    (NAF, "algo.max_grad_norm=-1", "algo.max_grad_norm must be >= 0, got -1"),
    (NAF, "algo.tau=0", "algo.tau must be in (0, 1], got 0"),
    (NAF_IM, "algo.imagination_horizon=0", f"algo.imagination_horizon must be >= 1 {WHEN} 0"),
    (NAF_IM, "algo.imagination_branches=0", f"algo.imagination_branches must be >= 1 {WHEN} 0"),
    (NAF_IM, "algo.imagination_every=-1", f"algo.imagination_every must be >= 1 {WHEN} -1"),
    (NAF_IM, "algo.imagined_updates=0", f"algo.imagined_updates must be >= 1 {WHEN} 0"),
    (NAF_IM, "algo.imagination_buffer_size=0",
     f"algo.imagination_buffer_size must be >= 1 {WHEN} 0"),
    (NAF_IM, "algo.model_ensemble=0", f"algo.model_ensemble must be >= 1 {WHEN} 0"),
    (NAF_IM, "algo.model_lr=0", f"algo.model_lr must be > 0 {WHEN} 0"),
    (NAF_IM, "algo.model_warmup=-1", f"algo.model_warmup must be >= 0 {WHEN} -1"),
    (NAF_IM, "algo.model_hidden_sizes=[]", "algo.model_hidden_sizes must be a non-empty list"),
    (NAF_IM, "algo.model_hidden_sizes=[64,0]", f"positive layer widths {WHEN} [64, 0]"),
    (NAF_IM, "algo.imagination_branches=65",
     "algo.imagination_branches=65 must be <= algo.batch_size=64"),
    (NAF_IM, "algo.n_step=3", "algo.imagination=true needs algo.n_step=1"),
]


@pytest.mark.parametrize("base,override,expected", BAD, ids=lambda c: str(c))
def test_a_bad_value_is_refused_before_training(base: list[str], override: str,
                                                 expected: str) -> None:
    with pytest.raises(ConfigError) as e:
        train_config(*base, override)
    assert expected in str(e.value)


@pytest.mark.parametrize("base", [TD3, DQN, A2C, TRPO, A3C, DDPG, SAC, DRQN, NAF, NAF_IM],
                         ids=lambda b: " ".join(b[::2]))
def test_the_shipped_defaults_pass(base: list[str]) -> None:
    train_config(*base)  # no ConfigError


def test_imagination_keys_are_checked_only_with_imagination_on() -> None:
    """Unused values do not stop a plain NAF run; the same values with imagination do."""
    bad = ["algo.imagination_horizon=0", "algo.model_lr=0", "algo.n_step=3"]
    train_config(*NAF, *bad)  # no ConfigError
    with pytest.raises(ConfigError, match="imagination_horizon"):
        train_config(*NAF_IM, *bad)


def test_one_error_names_one_key() -> None:
    with pytest.raises(ConfigError) as e:
        train_config(*NAF_IM, "algo.imagination_horizon=0")
    assert str(e.value) == f"algo.imagination_horizon must be >= 1 {WHEN} 0"
