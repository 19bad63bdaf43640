# @package _global_
# Pendulum-v1: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/ppo.yml, entry "Pendulum-v1" (marked "Tuned").
# The entry in our keys: n_envs 4 -> num_envs; n_steps 1024 (4 x 1024 = 4096 samples per
# rollout, 64 minibatches of SB3's default 64); gae_lambda 0.95; gamma 0.9; n_epochs 10;
# ent_coef 0; learning_rate 1e-3 -> lr (constant); clip_range 0.2 (constant);
# n_timesteps 1e5 -> total_steps.
# use_sde True, sde_sample_freq 4 -> use_sde, sde_sample_freq (generalized state-dependent
# exploration, Raffin et al. 2022; nets/policies.py: new noise at each rollout's start and
# every 4 steps; SB3's log_std_init 0 is then the initial log sigma of its noise matrix).
# Left to SB3's PPO defaults, as in configs/algo/ppo.yaml: batch_size 64, vf_coef 0.5,
# max_grad_norm 0.5, MlpPolicy (separate 64-64 tanh nets, orthogonal init, log_std_init 0).
algo:
  use_sde: true
  sde_sample_freq: 4
  num_envs: 4
  n_steps: 1024
  gae_lambda: 0.95
  gamma: 0.9
  n_epochs: 10
  ent_coef: 0.0
  lr: 0.001
  clip_range: 0.2
total_steps: 100000
