# @package _global_
# CartPole-v1: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/ppo.yml, entry "CartPole-v1" (marked "Tuned").
# The entry in our keys: n_envs 8 -> num_envs; n_steps 32 (8 x 32 = 256 samples per rollout,
# one minibatch of 256); gae_lambda 0.8; gamma 0.98; n_epochs 20; ent_coef 0;
# learning_rate lin_0.001 -> lr 0.001 with lr_schedule linear; clip_range lin_0.2 ->
# clip_range 0.2 with clip_range_schedule linear (both fall to 0 at total_steps);
# n_timesteps 1e5 -> total_steps.
# Left to SB3's PPO defaults by the entry, and already so in configs/algo/ppo.yaml: vf_coef 0.5,
# max_grad_norm 0.5, no value clipping, no target_kl, advantages normalised per minibatch,
# MlpPolicy (separate 64-64 tanh nets, orthogonal init). No `normalize`.
algo:
  num_envs: 8
  n_steps: 32
  batch_size: 256
  gae_lambda: 0.8
  gamma: 0.98
  n_epochs: 20
  ent_coef: 0.0
  lr: 0.001
  lr_schedule: linear
  clip_range: 0.2
  clip_range_schedule: linear
total_steps: 100000
