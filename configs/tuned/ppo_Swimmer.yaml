# @package _global_
# Swimmer-v5: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/ppo.yml, entry "Swimmer-v4".
# The zoo has no -v5 entry; its older one is used for -v5, as in the tuned a2c_/trpo_ files
# (Gymnasium's v5 changes some details of the older versions, so the zoo's scores are not
# for exactly this task).
# The entry in our keys: `<<: *mujoco-defaults` (normalize: true -> normalize_obs +
# normalize_reward; n_timesteps 1e6 -> total_steps) with gamma 0.9999; n_envs 4 -> num_envs;
# n_steps 1024 (4 x 1024 = 4096 samples per rollout); batch_size 256 (16 minibatches);
# learning_rate 6e-4 -> lr (constant); gae_lambda 0.98. The rest is SB3's PPO defaults, as in
# configs/algo/ppo.yaml: n_epochs 10, clip_range 0.2, ent_coef 0, vf_coef 0.5,
# max_grad_norm 0.5, separate 64-64 tanh nets, orthogonal init.
# normalize: true is VecNormalize with its defaults, observations AND rewards normalised
# (clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler; rl-zoo passes the entry's gamma
# to VecNormalize, and our reward scaler uses algo.gamma).
algo:
  num_envs: 4
  n_steps: 1024
  batch_size: 256
  gamma: 0.9999
  lr: 0.0006
  gae_lambda: 0.98
  normalize_obs: true
  normalize_reward: true
total_steps: 1000000
