# @package _global_
# Hopper-v5: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/ppo.yml, entry "Hopper-v4".
# The zoo has no -v5 entry; its older one is used for -v5, as in the tuned a2c_/trpo_ files
# (Gymnasium's v5 changes some details of the older versions, so the zoo's scores are not
# for exactly this task).
# The entry in our keys: normalize: true -> normalize_obs + normalize_reward; n_envs 1 ->
# num_envs; n_steps 512; batch_size 32 (16 minibatches per epoch); gamma 0.999;
# learning_rate 9.80828e-05 -> lr (constant); ent_coef 0.00229519; clip_range 0.2
# (constant); n_epochs 5; gae_lambda 0.99; max_grad_norm 0.7; vf_coef 0.835671;
# n_timesteps 1e6 -> total_steps;
# policy_kwargs "dict(log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU,
# net_arch=dict(pi=[256, 256], vf=[256, 256]))" -> log_std_init -2, ortho_init false (PyTorch's
# default init), activation relu, hidden_sizes [256, 256] (separate policy and value nets).
# normalize: true is VecNormalize with its defaults, observations AND rewards normalised
# (clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler; rl-zoo passes the entry's gamma
# to VecNormalize, and our reward scaler uses algo.gamma).
algo:
  num_envs: 1
  n_steps: 512
  batch_size: 32
  gamma: 0.999
  lr: 9.80828e-05
  ent_coef: 0.00229519
  clip_range: 0.2
  n_epochs: 5
  gae_lambda: 0.99
  max_grad_norm: 0.7
  vf_coef: 0.835671
  hidden_sizes: [256, 256]
  activation: relu
  log_std_init: -2.0
  ortho_init: false
  normalize_obs: true
  normalize_reward: true
total_steps: 1000000
