"""The tuned configs translated from SB3 rl-baselines3-zoo compose to the zoo's settings:
A2C and TRPO on Walker2d, Ant, Humanoid and Swimmer, and the files for DQN, A2C, TRPO, PPO,
DDPG, TD3 and SAC on classic control and MuJoCo added with benchmarks/matrix.py.

The expected values are copied by hand from the zoo, not read from our YAMLs: this test pins
the configs/tuned files it names (and the base configs/algo values they rely on) to the
source. Source: DLR-RM/rl-baselines3-zoo, commit 22e3ff2, hyperparams/<algo>.yml, the entry
of each env (MuJoCo: the -v4 entries, -v2 for PPO's InvertedDoublePendulum and Reacher; the
zoo has no -v5 entries, our env configs are -v5). Keys the entries leave unset take the
defaults of stable_baselines3 (A2C, PPO, DQN, DDPG, TD3, SAC) / sb3_contrib.TRPO and SB3's
MlpPolicy, as of the SB3 release the zoo pins. policy: MlpPolicy has no config key of its own
here; n_timesteps is checked as total_steps where the file sets it (the A2C/TRPO MuJoCo files
predate that and leave the 1e6 default).
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import pytest

from drlzoo.config import env_short_name
from tests.conftest import train_config

ENVS = ("Walker2d", "Ant", "Humanoid", "Swimmer")

# --- hyperparams/a2c.yml -----------------------------------------------------------------
# &mujoco-defaults (HalfCheetah-v4), merged into Walker2d-v4, Ant-v4, Humanoid-v4, Swimmer-v4:
#   normalize: true     -> VecNormalize defaults: norm_obs and norm_reward
# Swimmer-v4 adds gamma: 0.9999.
A2C_ZOO_ENTRY: dict[str, Any] = {"normalize_obs": True, "normalize_reward": True}
# What the entry leaves to stable_baselines3.A2C.__init__ (zoo key -> our key):
A2C_SB3_DEFAULTS: dict[str, Any] = {
    "num_envs": 1,  # n_envs (the zoo's default when an entry has none)
    "n_steps": 5,
    "gamma": 0.99,
    "gae_lambda": 1.0,
    "lr": 0.0007,  # learning_rate
    "ent_coef": 0.0,
    "vf_coef": 0.5,
    "max_grad_norm": 0.5,
    "rms_prop_alpha": 0.99,  # use_rms_prop=True: RMSprop(alpha=0.99, eps=rms_prop_eps)
    "rms_prop_eps": 1e-5,
    "normalize_advantage": False,
    "hidden_sizes": [64, 64],  # MlpPolicy net_arch: pi=[64, 64], vf=[64, 64]
    "ortho_init": True,
    "normalize_obs": False,  # no `normalize` (the zoo's default)
    "normalize_reward": False,
}

# --- hyperparams/trpo.yml ----------------------------------------------------------------
# &pybullet-defaults (HalfCheetahBulletEnv-v0) + n_timesteps 1e6 = &mujoco-defaults (Ant-v4),
# merged into Walker2d-v4, Humanoid-v4 (n_timesteps 2e6) and Swimmer-v4 (gamma: 0.9999):
TRPO_ZOO_ENTRY: dict[str, Any] = {
    "normalize_obs": True,  # normalize: true
    "normalize_reward": True,  # normalize: true
    "num_envs": 2,  # n_envs: 2
    "vf_batch_size": 128,  # batch_size: 128
    "n_steps": 1024,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "cg_iters": 25,  # cg_max_steps: 25
    "cg_damping": 0.1,
    "vf_epochs": 20,  # n_critic_updates: 20
    "vf_lr": 0.001,  # learning_rate: !!float 1e-3
    # sub_sampling_factor: 1 -- no key here (trpo.py never sub-samples)
}
# What the entry leaves to sb3_contrib.TRPO.__init__:
TRPO_SB3_DEFAULTS: dict[str, Any] = {
    "num_envs": 1,  # n_envs (the zoo's default when an entry has none)
    "n_steps": 2048,
    "vf_batch_size": 128,  # batch_size
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "cg_iters": 15,  # cg_max_steps
    "cg_damping": 0.1,
    "vf_epochs": 10,  # n_critic_updates
    "vf_lr": 0.001,  # learning_rate
    "normalize_obs": False,  # no `normalize`
    "normalize_reward": False,
    "max_kl": 0.01,  # target_kl (HalfCheetah-v4 alone sets 0.04)
    "line_search_shrink": 0.8,  # line_search_shrinking_factor
    "line_search_max_backtracks": 10,  # line_search_max_iter
    "normalize_advantage": True,
    "hidden_sizes": [64, 64],  # MlpPolicy net_arch: pi=[64, 64], vf=[64, 64]
    "ortho_init": True,
}

SWIMMER = {"gamma": 0.9999}  # both files: Swimmer-v4's own key

NORMALIZE = {"normalize_obs": True, "normalize_reward": True}  # normalize: true

# --- stable_baselines3 defaults of the other algorithms, in our keys ---------------------
PPO_SB3_DEFAULTS: dict[str, Any] = {
    "num_envs": 1, "n_steps": 2048, "batch_size": 64, "n_epochs": 10,
    "lr": 0.0003, "lr_schedule": "constant", "gamma": 0.99, "gae_lambda": 0.95,
    "clip_range": 0.2, "clip_range_schedule": "constant", "clip_range_vf": None,
    "ent_coef": 0.0, "vf_coef": 0.5, "max_grad_norm": 0.5, "target_kl": None,
    "normalize_advantage": True, "hidden_sizes": [64, 64], "activation": "tanh",
    "log_std_init": 0.0, "ortho_init": True, "normalize_obs": False, "normalize_reward": False,
}
DQN_SB3_DEFAULTS: dict[str, Any] = {
    "lr": 0.0001, "lr_schedule": "constant", "buffer_size": 1_000_000, "learning_starts": 100,
    "batch_size": 32, "tau": 1.0, "gamma": 0.99, "train_freq": 4, "gradient_steps": 1,
    "exploration_fraction": 0.1, "exploration_initial_eps": 1.0,
    "exploration_final_eps": 0.05, "max_grad_norm": 10.0, "huber": True,  # smooth_l1_loss
    "adam_eps": 1e-8,  # th.optim.Adam's own default (DQNPolicy passes no eps)
    "hidden_sizes": [64, 64], "double": False, "dueling": False, "prioritized": False,
    "n_step": 1, "normalize_obs": False,
    # target_update_interval 10000 counts env steps there, gradient steps here: every entry
    # below sets it, translated.
}
# TD3 and DDPG share TD3's defaults (DDPG = TD3 with one critic, no delay, no smoothing);
# learning_rate is one rate for actor and critics; net_arch [400, 300] for MlpPolicy.
OFF_POLICY_SB3_DEFAULTS: dict[str, Any] = {
    "learning_starts": 100, "batch_size": 256, "buffer_size": 1_000_000, "gamma": 0.99,
    "tau": 0.005, "train_freq": 1, "gradient_steps": 1, "hidden_sizes": [400, 300],
    "actor_lr": 0.001, "critic_lr": 0.001, "n_step": 1, "prioritized": False,
}
DDPG_SB3_DEFAULTS = {**OFF_POLICY_SB3_DEFAULTS,
                     "critic_weight_decay": 0.0,  # SB3's Adam without weight decay
                     "final_layer_init": 0.0}  # PyTorch's default init of every layer
TD3_SB3_DEFAULTS = {**OFF_POLICY_SB3_DEFAULTS,
                    "policy_delay": 2, "policy_noise": 0.2,  # target_policy_noise
                    "noise_clip": 0.5}  # target_noise_clip
SAC_SB3_DEFAULTS: dict[str, Any] = {
    **OFF_POLICY_SB3_DEFAULTS, "hidden_sizes": [256, 256],
    "actor_lr": 0.0003, "critic_lr": 0.0003, "alpha_lr": 0.0003,  # learning_rate 3e-4
    "autotune": True, "init_alpha": 1.0,  # ent_coef 'auto' (initial value 1)
    "target_entropy": None,  # 'auto': -dim(A)
}
DEFAULTS = {"a2c": A2C_SB3_DEFAULTS, "trpo": TRPO_SB3_DEFAULTS, "ppo": PPO_SB3_DEFAULTS,
            "dqn": DQN_SB3_DEFAULTS, "ddpg": DDPG_SB3_DEFAULTS, "td3": TD3_SB3_DEFAULTS,
            "sac": SAC_SB3_DEFAULTS}

# noise_type 'normal', noise_std 0.1 (NormalActionNoise in SB3's [-1, 1] scale):
DDPG_NORMAL = {"noise": "gaussian", "noise_std": 0.1}
TD3_NORMAL = {"exploration_noise": 0.1}
# mujoco-defaults of td3.yml and ddpg.yml (HalfCheetah-v4), merged into Hopper-v4,
# Walker2d-v4, Humanoid-v4 (n_timesteps 2e6) and Swimmer-v4 (gamma 0.9999):
TD3_DDPG_MUJOCO = {"learning_starts": 10_000, "batch_size": 256, "total_steps": 1_000_000}
MUJOCO_OWN: dict[str, dict[str, Any]] = {
    "Hopper": {}, "Walker2d": {}, "Humanoid": {"total_steps": 2_000_000},
    "Swimmer": {"gamma": 0.9999},
}
# sac.yml's mujoco-defaults (learning_starts 10000, n_timesteps 1e6) into Ant-v4, Hopper-v4,
# Walker2d-v4, Humanoid-v4 (2e6) and Swimmer-v4 (gamma 0.999, not TD3's 0.9999):
SAC_MUJOCO_OWN: dict[str, dict[str, Any]] = {
    "Ant": {}, "Hopper": {}, "Walker2d": {}, "Humanoid": {"total_steps": 2_000_000},
    "Swimmer": {"gamma": 0.999},
}

# (algo, env) -> the entry in our keys (total_steps: its n_timesteps). Where a key has no
# counterpart here (gSDE, A2C's lin_ schedule, TD3's OU noise) the file's stated nearest
# setting is what is pinned, with the entry's value in the comment.
ENTRIES: dict[tuple[str, str], dict[str, Any]] = {
    # hyperparams/dqn.yml. target_update_interval: env steps there, gradient steps here
    # (env steps x gradient_steps / train_freq); gradient_steps -1 = train_freq * n_envs.
    ("dqn", "CartPole"): {"lr": 0.0023, "batch_size": 64, "buffer_size": 100_000,
                          "learning_starts": 1000, "gamma": 0.99,
                          "target_update_interval": 128,  # 10 < train_freq: once per phase
                          "train_freq": 256, "gradient_steps": 128,
                          "exploration_fraction": 0.16, "exploration_final_eps": 0.04,
                          "hidden_sizes": [256, 256], "total_steps": 50_000},
    ("dqn", "Acrobot"): {"lr": 0.00063, "batch_size": 128, "buffer_size": 50_000,
                         "learning_starts": 0, "gamma": 0.99,
                         "target_update_interval": 250,  # 250 env steps x 4 / 4
                         "train_freq": 4, "gradient_steps": 4,  # -1
                         "exploration_fraction": 0.12, "exploration_final_eps": 0.1,
                         "hidden_sizes": [256, 256], "total_steps": 100_000},
    ("dqn", "MountainCar"): {"lr": 0.004, "batch_size": 128, "buffer_size": 10_000,
                             "learning_starts": 1000, "gamma": 0.98,
                             "target_update_interval": 300,  # 600 env steps x 8 / 16
                             "train_freq": 16, "gradient_steps": 8,
                             "exploration_fraction": 0.2, "exploration_final_eps": 0.07,
                             "hidden_sizes": [256, 256], "total_steps": 120_000},
    # hyperparams/a2c.yml
    ("a2c", "CartPole"): {"num_envs": 8, "ent_coef": 0.0, "total_steps": 500_000},
    ("a2c", "Acrobot"): {**NORMALIZE, "num_envs": 16, "ent_coef": 0.0, "total_steps": 500_000},
    ("a2c", "MountainCar"): {**NORMALIZE, "num_envs": 16, "ent_coef": 0.0,
                             "total_steps": 1_000_000},
    ("a2c", "Pendulum"): {**NORMALIZE, "num_envs": 8, "ent_coef": 0.0, "max_grad_norm": 0.5,
                          "n_steps": 8, "gae_lambda": 0.9, "vf_coef": 0.4, "gamma": 0.9,
                          "normalize_advantage": False,
                          "lr": 0.0007,  # lin_7e-4: no lr schedule for A2C, its start
                          "ortho_init": False, "total_steps": 1_000_000,
                          "use_sde": True, "log_std_init": -2.0},  # gSDE
    ("a2c", "MountainCarContinuous"): {**NORMALIZE, "num_envs": 4, "n_steps": 100,
                                       "ent_coef": 0.0, "ortho_init": False,
                                       "use_sde": True, "sde_sample_freq": 16,
                                       "total_steps": 100_000},
    # hyperparams/trpo.yml
    ("trpo", "CartPole"): {"num_envs": 2, "n_steps": 512, "vf_batch_size": 512,
                           "cg_damping": 0.001, "gae_lambda": 0.98, "gamma": 0.99,
                           "vf_lr": 0.001, "vf_epochs": 20, "total_steps": 100_000},
    ("trpo", "Pendulum"): {"num_envs": 2, "n_steps": 1024, "gamma": 0.9, "vf_epochs": 15,
                           "use_sde": True, "sde_sample_freq": 4, "total_steps": 100_000},
    ("trpo", "Acrobot"): {**NORMALIZE, "num_envs": 2, "n_steps": 1024, "total_steps": 100_000},
    ("trpo", "MountainCar"): {**NORMALIZE, "num_envs": 2, "n_steps": 1024, "vf_epochs": 20,
                              "total_steps": 100_000},
    ("trpo", "MountainCarContinuous"): {**NORMALIZE, "num_envs": 2, "use_sde": True,
                                        "sde_sample_freq": 4, "total_steps": 50_000},
    # hyperparams/ppo.yml
    ("ppo", "MountainCar"): {**NORMALIZE, "num_envs": 16, "n_steps": 16, "gae_lambda": 0.98,
                             "gamma": 0.99, "n_epochs": 4, "ent_coef": 0.0,
                             "total_steps": 1_000_000},
    ("ppo", "MountainCarContinuous"): {**NORMALIZE, "num_envs": 1, "batch_size": 256,
                                       "n_steps": 8, "gamma": 0.9999, "lr": 7.77e-05,
                                       "ent_coef": 0.00429, "clip_range": 0.1,
                                       "n_epochs": 10, "gae_lambda": 0.9,
                                       "max_grad_norm": 5.0, "vf_coef": 0.19,
                                       "ortho_init": False,
                                       "use_sde": True, "log_std_init": -3.29,  # gSDE's
                                       "total_steps": 20_000},
    ("ppo", "InvertedDoublePendulum"): {**NORMALIZE, "num_envs": 1, "batch_size": 512,
                                        "n_steps": 128, "gamma": 0.98, "lr": 0.000155454,
                                        "ent_coef": 1.05057e-06, "clip_range": 0.4,
                                        "n_epochs": 10, "gae_lambda": 0.8,
                                        "max_grad_norm": 0.5, "vf_coef": 0.695929,
                                        "total_steps": 1_000_000},
    ("ppo", "Reacher"): {**NORMALIZE, "num_envs": 1, "batch_size": 32, "n_steps": 512,
                         "gamma": 0.9, "lr": 0.000104019, "ent_coef": 7.52585e-08,
                         "clip_range": 0.3, "n_epochs": 5, "gae_lambda": 1.0,
                         "max_grad_norm": 0.9, "vf_coef": 0.950368, "total_steps": 1_000_000},
    # hyperparams/ddpg.yml and td3.yml (the same entries)
    ("ddpg", "Pendulum"): {**DDPG_NORMAL, "gamma": 0.98, "buffer_size": 200_000,
                           "learning_starts": 10_000, "total_steps": 20_000},
    ("td3", "Pendulum"): {**TD3_NORMAL, "gamma": 0.98, "buffer_size": 200_000,
                          "learning_starts": 10_000, "total_steps": 20_000},
    # noise_type 'ornstein-uhlenbeck', noise_std 0.5, SB3's theta 0.15 and dt 1e-2:
    ("ddpg", "MountainCarContinuous"): {"noise": "ou", "ou_theta": 0.0015,  # theta * dt
                                        "noise_std": 0.05,  # sigma * sqrt(dt)
                                        "total_steps": 300_000},
    ("td3", "MountainCarContinuous"): {"noise": "ou", "ou_theta": 0.0015,  # the same
                                       "exploration_noise": 0.05,  # process as DDPG's
                                       "total_steps": 300_000},
    **{(algo, env): {**noise, **TD3_DDPG_MUJOCO, **own}
       for algo, noise in [("ddpg", DDPG_NORMAL), ("td3", TD3_NORMAL)]
       for env, own in MUJOCO_OWN.items()},
    # hyperparams/sac.yml
    ("sac", "MountainCarContinuous"): {"actor_lr": 0.0003, "critic_lr": 0.0003,
                                       "alpha_lr": 0.0003, "buffer_size": 50_000,
                                       "batch_size": 512,
                                       "autotune": False, "init_alpha": 0.1,  # ent_coef 0.1
                                       "train_freq": 32, "gradient_steps": 32,
                                       "gamma": 0.9999, "tau": 0.01, "learning_starts": 0,
                                       "hidden_sizes": [64, 64], "total_steps": 50_000,
                                       "use_sde": True, "log_std_init": -3.67},  # gSDE
    **{("sac", env): {"learning_starts": 10_000, "total_steps": 1_000_000, **own}
       for env, own in SAC_MUJOCO_OWN.items()},
}


def expected(algo: str, env: str) -> dict[str, Any]:
    if (algo, env) in ENTRIES:
        return {**DEFAULTS[algo], **ENTRIES[(algo, env)]}
    base = {
        "a2c": {**A2C_SB3_DEFAULTS, **A2C_ZOO_ENTRY},
        "trpo": {**TRPO_SB3_DEFAULTS, **TRPO_ZOO_ENTRY},
    }[algo]
    return {**base, **(SWIMMER if env == "Swimmer" else {})}


PAIRS = [(algo, env) for env in ENVS for algo in ("a2c", "trpo")] + sorted(ENTRIES)


@pytest.mark.parametrize("algo,env", PAIRS, ids=[f"{a}-{e}" for a, e in PAIRS])
def test_tuned_config_is_the_zoo_setting(algo: str, env: str) -> None:
    tc = train_config(f"algo={algo}", f"env={env}")
    assert tc.algo.name == algo
    assert env_short_name(tc.env.id) == env
    want = expected(algo, env)
    got = {key: tc.total_steps if key == "total_steps" else getattr(tc.algo, key)
           for key in want}
    assert got == want


# The Double, Dueling and PER DQN presets: rl-zoo has DQN entries only, so their tuned files
# for Acrobot and MountainCar are DQN's (as the CartPole ones start from DQN's, before their
# re-tuning), and only each preset's own switches differ.
PRESET_SWITCHES: dict[str, dict[str, Any]] = {
    "double_dqn": {"double": True},
    "dueling_dqn": {"dueling": True, "double": True},
    "per_dqn": {"prioritized": True, "double": True},
}


@pytest.mark.parametrize("env", ["Acrobot", "MountainCar"])
@pytest.mark.parametrize("preset", sorted(PRESET_SWITCHES))
def test_dqn_presets_take_dqns_zoo_setting(preset: str, env: str) -> None:
    dqn, tc = train_config("algo=dqn", f"env={env}"), train_config(f"algo={preset}", f"env={env}")
    assert tc.total_steps == dqn.total_steps == ENTRIES[("dqn", env)]["total_steps"]
    mine, base = asdict(tc.algo), asdict(dqn.algo)
    differ = {k: v for k, v in mine.items() if base[k] != v}
    assert differ == {"name": preset, **PRESET_SWITCHES[preset]}
