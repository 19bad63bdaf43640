# @package _global_
# Optuna (TPE) search over SAC's learning rates, soft-update rate, batch size and discount,
# maximising the final evaluation return:
#   python -m drlzoo.train -m +sweep=optuna_sac algo=sac env=Pendulum total_steps=20000
# Best parameters: <sweep dir>/optimization_results.yaml.
defaults:
  - override /hydra/sweeper: optuna

hydra:
  sweeper:
    direction: maximize
    study_name: sac
    n_trials: 20
    n_jobs: 1
    sampler:
      seed: 0
    params:
      algo.actor_lr: tag(log, interval(1e-4, 3e-3))
      algo.critic_lr: tag(log, interval(1e-4, 3e-3))
      algo.tau: tag(log, interval(1e-3, 5e-2))
      algo.batch_size: choice(64, 128, 256)
      algo.gamma: choice(0.95, 0.98, 0.99)
