# @package _global_
# HalfCheetah-v5: normalised observations, as SB3 rl-zoo does for its on-policy MuJoCo runs
# (the values here were not checked against its trpo.yml); the rest are the SB3-contrib
# TRPO defaults of configs/algo/trpo.yaml.
algo:
  normalize_obs: true
