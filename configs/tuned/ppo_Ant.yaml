# @package _global_
# Ant-v5: SB3 rl-zoo's PPO setting. Source: rl-baselines3-zoo (DLR-RM, commit 22e3ff2)
# hyperparams/ppo.yml, entry "Ant-v4".
# The zoo has no -v5 entry; its older one is used for -v5, as in the tuned a2c_/trpo_ files
# (Gymnasium's v5 changes some details of the older versions, so the zoo's scores are not
# for exactly this task).
# The entry is rl-zoo's "mujoco-defaults" anchor as it stands: normalize: true ->
# normalize_obs + normalize_reward, n_timesteps 1e6 -> total_steps, policy MlpPolicy. The
# rest is SB3's PPO defaults, which configs/algo/ppo.yaml already has: 1 env, n_steps 2048,
# batch_size 64, n_epochs 10, lr 3e-4, gamma 0.99, gae_lambda 0.95, clip_range 0.2,
# ent_coef 0, vf_coef 0.5, max_grad_norm 0.5, separate 64-64 tanh nets, orthogonal init.
# normalize: true is VecNormalize with its defaults, observations AND rewards normalised
# (clip 10, eps 1e-8, as our ObsNormalizer/RewardScaler; rl-zoo passes the entry's gamma
# to VecNormalize, and our reward scaler uses algo.gamma).
algo:
  normalize_obs: true
  normalize_reward: true
total_steps: 1000000
