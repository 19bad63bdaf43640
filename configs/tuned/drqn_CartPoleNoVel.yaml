# @package _global_
# CartPoleNoVel (CartPole-v1 without velocities): the Atari values do not fit a task of a
# few hundred thousand steps. The scale follows DQN's CartPole values (tuned/dqn_CartPole.yaml)
# and the choices below were checked by runs of 150,000 steps, seeds 1 and 2 (the issue-13
# closing note lists them): without normalize_obs every variant tried (stored state, burn-in,
# soft targets, faster epsilon) hovered near the memory-less plateau (150-300). The running
# observation statistics make the small step-to-step changes of position and angle, from
# which the LSTM infers the velocities, visible; SB3 rl-zoo normalizes CartPoleNoVel too
# (`normalize: true` for RecurrentPPO). Double targets held the learned policy better than
# single ones. The replay keeps the whole run (300k), so the early failures stay in it once
# the episodes last 500 steps, and the learning rate falls linearly to 0 (SB3 rl-zoo's lin_
# schedules), so late updates move the greedy policy less.
# The last three values come from the 300k-step trials on seeds 0-2 (benchmarks/README.md,
# "DRQN trials"): with gamma 0.99 and a hard refresh every 1,000 updates, the final
# evaluations were 260.4, 500.0 and 201.4 (median 260.4); soft targets (Polyak tau 0.004
# after every update: a time constant of 250 updates) gave 112.8, 490.4, 499.2, with seed 0
# stuck on the memory-less plateau at lr 5e-4; lr 7e-4 got seed 0 off it, but seeds 0 and 1
# then learned and declined together from ~230k (249.1, 318.3) while Q rose towards
# 1 / (1 - gamma) = 100. A shorter horizon keeps the two actions' values further apart
# relative to Q (the reason to try it, not a measured cause): gamma 0.98 (a 50-step horizon,
# rl-zoo's value in many of its tuned entries) gave 450.5, 262.7 and 500.0, a median of
# 450.5 (seed 0: first >= 400 at 95k, 426-492 from 240k to 300k; seed 2: 410-500 at all but
# one evaluation (270 at 200k) from 110k; seed 1: 400-500 from 30k to 100k, then 218-359 from
# 140k). The evaluation return is undiscounted, so gamma is a choice of the learner, not of
# the task.
algo:
  lr: 0.0007
  lr_schedule: linear
  gamma: 0.98
  batch_size: 32
  buffer_size: 300000
  learning_starts: 1000
  tau: 0.004
  target_update_interval: 1
  train_freq: 4
  gradient_steps: 1
  exploration_fraction: 0.1
  exploration_final_eps: 0.02
  hidden_sizes: [64]
  recurrent_hidden: 64
  double: true
  normalize_obs: true
# The issue's budget (as SB3 rl-zoo's n_timesteps per env): `python -m drlzoo.train algo=drqn
# env=CartPoleNoVel` runs 300,000 steps with no overrides.
total_steps: 300000
