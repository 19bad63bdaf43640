# @package _global_
# A2C on Atari (this file for Pong, tuned/a2c_Breakout.yaml takes it for Breakout): SB3
# rl-zoo's Atari settings (hyperparams/a2c.yml, "atari": 16 envs, ent_coef 0.01, vf_coef
# 0.25, RMSprop eps 1e-5, 10M steps); the rest is configs/algo/a2c.yaml (the paper's and
# baselines' values: n_steps 5, lr 7e-4, alpha 0.99, gradient norm 0.5). rl-zoo's RMSprop
# is TF-like (eps inside the square root); ours adds it outside, as torch.optim.RMSprop.
# The network for frames is the Nature CNN shared by policy and value (agents/onpolicy_common.py).
algo:
  num_envs: 16
  ent_coef: 0.01
  vf_coef: 0.25
  rms_prop_eps: 0.00001
total_steps: 10000000
