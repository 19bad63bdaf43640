# @package _global_
# Optuna (TPE) search over TD3's learning rates, soft-update rate and policy noise,
# maximising the final evaluation return that the trainer returns:
#   python -m drlzoo.train -m +sweep=optuna_td3 algo=td3 env=Pendulum total_steps=20000
# Best parameters: <sweep dir>/optimization_results.yaml.
defaults:
  - override /hydra/sweeper: optuna

hydra:
  sweeper:
    direction: maximize
    study_name: td3
    n_trials: 20
    n_jobs: 1
    sampler:
      seed: 0
    params:
      algo.actor_lr: tag(log, interval(1e-4, 3e-3))
      algo.critic_lr: tag(log, interval(1e-4, 3e-3))
      algo.tau: tag(log, interval(1e-3, 5e-2))
      algo.policy_noise: interval(0.1, 0.4)
