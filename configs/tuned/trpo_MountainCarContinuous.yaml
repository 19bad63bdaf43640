# @package _global_
# MountainCarContinuous-v0: SB3 rl-zoo's TRPO setting. Source: rl-baselines3-zoo (DLR-RM,
# commit 22e3ff2) hyperparams/trpo.yml, entry "MountainCarContinuous-v0" (marked "Tuned").
# The entry in our keys: normalize: True (VecNormalize's defaults: observations AND rewards
# normalised, clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler) -> normalize_obs +
# normalize_reward; n_envs 2 -> num_envs; n_timesteps 50000 -> total_steps.
# use_sde True, sde_sample_freq 4 -> use_sde, sde_sample_freq (generalized state-dependent
# exploration, Raffin et al. 2022; nets/policies.py: new noise at each rollout's start and
# every 4 steps; SB3's log_std_init 0 is then the initial log sigma of its noise matrix).
# Left to SB3-contrib's TRPO defaults by the entry: cg_max_steps 15 -> cg_iters 15 (set here:
# configs/algo/trpo.yaml has the paper's 10); n_steps 2048 (2 x 2048 = 4096 samples per
# update), gamma 0.99, gae_lambda 0.95, learning_rate 1e-3 (vf_lr),
# n_critic_updates 10 (vf_epochs), batch_size 128 (vf_batch_size), cg_damping 0.1, target_kl
# 0.01 (max_kl), line search 0.8 / 10, normalize_advantage true, separate 64-64 tanh nets,
# orthogonal init, log_std_init 0: these are already so in configs/algo/trpo.yaml.
algo:
  use_sde: true
  sde_sample_freq: 4
  num_envs: 2
  cg_iters: 15
  normalize_obs: true
  normalize_reward: true
total_steps: 50000
