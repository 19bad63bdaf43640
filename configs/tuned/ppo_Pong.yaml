# @package _global_
# PPO on Atari (this file for Pong, tuned/ppo_Breakout.yaml takes it for Breakout): SB3
# rl-zoo's Atari settings (hyperparams/ppo.yml, "atari": 8 envs, n_steps 128, 4 epochs,
# minibatch 256, lr lin_2.5e-4, clip lin_0.1, vf_coef 0.5, ent_coef 0.01, 10M steps), the
# values of the PPO paper's Atari table (Schulman et al. 2017, Table 5) with its linear
# annealing. The network for frames is the Nature CNN shared by policy and value.
algo:
  num_envs: 8
  n_steps: 128
  n_epochs: 4
  batch_size: 256
  lr: 0.00025
  lr_schedule: linear
  clip_range: 0.1
  clip_range_schedule: linear
  vf_coef: 0.5
  ent_coef: 0.01
total_steps: 10000000
