# @package _global_
# Optuna (TPE) search over DQN's learning rate, target-update interval, exploration and
# batch size, maximising the final evaluation return:
#   python -m drlzoo.train -m +sweep=optuna_dqn algo=dqn env=CartPole total_steps=50000
# Best parameters: <sweep dir>/optimization_results.yaml.
defaults:
  - override /hydra/sweeper: optuna

hydra:
  sweeper:
    direction: maximize
    study_name: dqn
    n_trials: 20
    n_jobs: 1
    sampler:
      seed: 0
    params:
      algo.lr: tag(log, interval(1e-5, 1e-2))
      algo.target_update_interval: choice(10, 100, 1000)
      algo.exploration_fraction: interval(0.05, 0.5)
      algo.batch_size: choice(32, 64, 128)
