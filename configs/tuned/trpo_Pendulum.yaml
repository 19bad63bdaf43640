# @package _global_
# Pendulum-v1: SB3 rl-zoo's TRPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/trpo.yml, entry "Pendulum-v1" (marked "Tuned").
# The entry in our keys: n_envs 2 -> num_envs; n_steps 1024; gamma 0.9; n_critic_updates 15
# -> vf_epochs; n_timesteps 1e5 -> total_steps. No `normalize`.
# use_sde True, sde_sample_freq 4 -> use_sde, sde_sample_freq (generalized state-dependent
# exploration, Raffin et al. 2022; nets/policies.py: new noise at each rollout's start and
# every 4 steps; SB3's log_std_init 0 is then the initial log sigma of its noise matrix).
# Left to SB3-contrib's TRPO defaults by the entry: cg_max_steps 15 -> cg_iters 15 (set here:
# configs/algo/trpo.yaml has the paper's 10); learning_rate 1e-3 (vf_lr), batch_size 128
# (vf_batch_size), gae_lambda 0.95, cg_damping 0.1, target_kl 0.01 (max_kl), line search 0.8 /
# 10, normalize_advantage true, separate 64-64 tanh nets, orthogonal init, log_std_init 0:
# these are already so in configs/algo/trpo.yaml.
algo:
  use_sde: true
  sde_sample_freq: 4
  num_envs: 2
  n_steps: 1024
  gamma: 0.9
  vf_epochs: 15
  cg_iters: 15
total_steps: 100000
