# @package _global_
# MountainCarContinuous-v0: SB3 rl-zoo's A2C setting. Source: rl-baselines3-zoo (DLR-RM,
# commit 22e3ff2) hyperparams/a2c.yml, entry "MountainCarContinuous-v0" (marked "Tuned").
# The entry in our keys: normalize: true (VecNormalize's defaults: observations AND rewards
# normalised, clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler) -> normalize_obs +
# normalize_reward; n_envs 4 -> num_envs; n_steps 100; ent_coef 0; policy_kwargs
# ortho_init=False -> ortho_init false (PyTorch's default init); policy_kwargs
# log_std_init=0.0 (our A2C's Gaussian starts at log-std 0 too); n_timesteps 1e5 ->
# total_steps.
# use_sde True, sde_sample_freq 16 -> use_sde, sde_sample_freq (generalized state-dependent
# exploration, Raffin et al. 2022; nets/policies.py: new noise at each rollout's start and
# every 16 steps); log_std_init 0 is then the initial log sigma of gSDE's noise matrix.
# The rest is SB3's A2C defaults: lr 7e-4 (constant), gamma 0.99, gae_lambda 1, vf_coef 0.5,
# max_grad_norm 0.5, RMSprop alpha 0.99 / eps 1e-5, no advantage normalisation, separate 64-64
# tanh policy and value nets; configs/algo/a2c.yaml already has these.
algo:
  use_sde: true
  sde_sample_freq: 16
  num_envs: 4
  n_steps: 100
  ent_coef: 0.0
  ortho_init: false
  normalize_obs: true
  normalize_reward: true
total_steps: 100000
