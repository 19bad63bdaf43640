# @package _global_
# HalfCheetah-v5: SB3 rl-zoo's A2C setting for the MuJoCo tasks (hyperparams/a2c.yml; the
# published 1M-step numbers in shared/BENCHMARKS.md): SB3's defaults with normalised
# observations, i.e. one env, 5-step rollouts and no entropy bonus.
algo:
  num_envs: 1
  ent_coef: 0.0
  normalize_obs: true
