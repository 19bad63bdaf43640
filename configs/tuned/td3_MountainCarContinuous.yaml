# @package _global_
# MountainCarContinuous-v0: SB3 rl-zoo's TD3 setting. Source: rl-baselines3-zoo (DLR-RM,
# commit 22e3ff2) hyperparams/td3.yml, entry "MountainCarContinuous-v0" (marked "Tuned").
# The entry in our keys: noise_type 'ornstein-uhlenbeck', noise_std 0.5 -> noise ou with
# ou_theta 0.0015 and exploration_noise 0.05 (see below); gradient_steps 1; train_freq 1;
# learning_rate 1e-3 (one rate for actor and critics) -> actor_lr, critic_lr; batch_size 256;
# policy_kwargs net_arch [400, 300] -> hidden_sizes (actor and critics); n_timesteps 300000
# -> total_steps.
# The OU noise, as in tuned/ddpg_MountainCarContinuous.yaml: rl-zoo builds SB3's
# OrnsteinUhlenbeckActionNoise(sigma=0.5) with its defaults theta 0.15 and dt 1e-2,
# x <- x + theta (0 - x) dt + sigma sqrt(dt) N(0, 1), reset at each episode's end, in SB3's
# [-1, 1] action scale. drlzoo's process is x <- x - theta x + sigma N(0, 1), zeroed at each
# training episode's start (agents/common.py): the same process with ou_theta = 0.15 x 0.01
# and sigma = exploration_noise = 0.5 x sqrt(0.01) = 0.05. Its values are strongly correlated
# (a push one way lasts hundreds of steps), which is what drives the car up the hill.
# Left to SB3's TD3 defaults by the entry, which differ from configs/algo/td3.yaml and are set
# here: learning_starts 100 (ours 1000). Already so in configs/algo/td3.yaml: buffer_size 1e6,
# gamma 0.99, tau 0.005, policy_delay 2, target_policy_noise 0.2 (policy_noise),
# target_noise_clip 0.5 (noise_clip), two critics, ReLU hidden layers.
algo:
  noise: ou
  exploration_noise: 0.05
  ou_theta: 0.0015
  gradient_steps: 1
  train_freq: 1
  actor_lr: 0.001
  critic_lr: 0.001
  batch_size: 256
  hidden_sizes: [400, 300]
  learning_starts: 100
total_steps: 300000
