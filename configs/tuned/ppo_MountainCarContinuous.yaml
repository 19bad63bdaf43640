# @package _global_
# MountainCarContinuous-v0: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM,
# commit 22e3ff2) hyperparams/ppo.yml, entry "MountainCarContinuous-v0" (marked "Tuned").
# The entry in our keys: normalize: true -> normalize_obs + normalize_reward; n_envs 1 ->
# num_envs; n_steps 8; batch_size 256, larger than the 8-sample rollout: SB3 then warns and
# trains on one minibatch of the whole rollout, and so does drlzoo (configs/algo/ppo.yaml);
# gamma 0.9999; learning_rate 7.77e-05 -> lr (constant); ent_coef 0.00429; clip_range 0.1
# (constant); n_epochs 10; gae_lambda 0.9; max_grad_norm 5; vf_coef 0.19; policy_kwargs
# ortho_init=False -> ortho_init false (PyTorch's default init); n_timesteps 20000 ->
# total_steps.
# use_sde True -> use_sde (generalized state-dependent exploration, Raffin et al. 2022;
# nets/policies.py), sde_sample_freq left at SB3's -1 (new noise at each rollout's start);
# policy_kwargs log_std_init=-3.29 -> log_std_init, the initial log sigma of gSDE's noise
# matrix (the action noise is that matrix applied to the policy's last hidden features).
# normalize: true is VecNormalize with its defaults, observations AND rewards normalised
# (clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler; rl-zoo passes the entry's gamma
# to VecNormalize, and our reward scaler uses algo.gamma).
# Left to SB3's PPO defaults, as in configs/algo/ppo.yaml: separate 64-64 tanh nets.
algo:
  use_sde: true
  log_std_init: -3.29
  num_envs: 1
  n_steps: 8
  batch_size: 256
  gamma: 0.9999
  lr: 7.77e-05
  ent_coef: 0.00429
  clip_range: 0.1
  n_epochs: 10
  gae_lambda: 0.9
  max_grad_norm: 5.0
  vf_coef: 0.19
  ortho_init: false
  normalize_obs: true
  normalize_reward: true
total_steps: 20000
