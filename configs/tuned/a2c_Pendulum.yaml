# @package _global_
# Pendulum-v1: SB3 rl-zoo's A2C setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/a2c.yml, entry "Pendulum-v1" (marked "Tuned").
# The entry in our keys: normalize: true (VecNormalize's defaults: observations AND rewards
# normalised, clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler; rl-zoo passes the entry's
# gamma to VecNormalize, and our reward scaler uses algo.gamma) -> normalize_obs +
# normalize_reward; n_envs 8 -> num_envs; n_steps 8; gamma 0.9; gae_lambda 0.9; ent_coef 0;
# vf_coef 0.4; max_grad_norm 0.5; use_rms_prop true (RMSprop, as ours); normalize_advantage
# false; policy_kwargs ortho_init=False -> ortho_init false (PyTorch's default init);
# n_timesteps 1e6 -> total_steps.
# NOT mapped, and the nearest setting taken instead:
# - learning_rate lin_7e-4 (falling linearly to 0): A2C has no lr schedule here, so lr is
#   the schedule's start, 7e-4, held constant;
# So rl-zoo's Pendulum score is not for exactly this setting.
# Mapped since gSDE exists here: use_sde True -> use_sde (generalized state-dependent
# exploration, Raffin et al. 2022; nets/policies.py), sde_sample_freq left at SB3's -1 (new
# noise at each rollout's start); policy_kwargs log_std_init=-2 -> log_std_init, the initial
# log sigma of gSDE's noise matrix.
# Left to SB3's A2C defaults, as in configs/algo/a2c.yaml: RMSprop alpha 0.99 / eps 1e-5,
# separate 64-64 tanh policy and value nets.
algo:
  use_sde: true
  log_std_init: -2.0
  num_envs: 8
  n_steps: 8
  gamma: 0.9
  gae_lambda: 0.9
  lr: 0.0007
  ent_coef: 0.0
  vf_coef: 0.4
  max_grad_norm: 0.5
  normalize_advantage: false
  ortho_init: false
  normalize_obs: true
  normalize_reward: true
total_steps: 1000000
