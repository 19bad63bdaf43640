# @package _global_
# CartPoleNoVel (CartPole-v1 without velocities): the Atari values do not fit a task of a
# few hundred thousand steps; DQN's CartPole values (tuned/dqn_CartPole.yaml) set the scale.
algo:
  lr: 0.001
  batch_size: 32
  buffer_size: 100000
  learning_starts: 1000
  target_update_interval: 500
  train_freq: 4
  gradient_steps: 1
  exploration_fraction: 0.1
  exploration_final_eps: 0.02
  hidden_sizes: [64]
  recurrent_hidden: 64
# The issue's budget (as SB3 rl-zoo's n_timesteps per env): `python -m drlzoo.train algo=drqn
# env=CartPoleNoVel` runs 300,000 steps with no overrides.
total_steps: 300000
