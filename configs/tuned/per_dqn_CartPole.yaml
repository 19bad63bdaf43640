# @package _global_
# CartPole-v1: SB3 rl-zoo's tuned DQN values (tuned/dqn_CartPole.yaml) re-tuned for this
# preset; two of them changed (lr, exploration_final_eps). With rl-zoo's values the preset
# solved CartPole and then collapsed again (final evaluations at 50k, seeds 0-2: 180/500/129).
# Found by the project's Optuna sweep over lr, target_update_interval,
# exploration_final_eps, batch_size and max_grad_norm (16 trials on seed 0, objective: the
# final evaluation at 50k steps):
#   python -m drlzoo.train -m +sweep=optuna_dqn_cartpole algo=per_dqn env=CartPole
# These are its trial 4 (final evaluation 500 on seed 0), checked on
# seeds 1 and 2: 500 and 173.4 (the dueling preset's choice, the same trial here); the
# re-run 3-seed table is benchmarks/results/cartpole_50k.md.
# Not robust across CPUs: on the Zen 4 AMD EPYC (2026-12-21) the classic-control matrix's
# seeds 0-2 end at 256.0, 307.5, 356.5 (benchmarks/results/matrix_classic.md), though two of
# them pass 475 on the way (500 at 45k; 500 from 35k to 45k). Tried there, final evaluations
# at 50k: lr 1e-3 (seeds 0-2: 241.5, 500, 500; fresh seeds 3-5: 264.0, 319.4, 82.1), lr 5.75e-4
# (rl-zoo's 2.3e-3 / 4, the PER paper's rule; 482.8, 158.9, 181.0), one gradient step every 2
# env steps instead of rl-zoo's 128 every 256 (seeds 0-5: 500, 296.5, 474.6, 313.0, 235.6,
# 500).
# Every setting solves CartPole at some evaluation on most seeds and none holds it to the
# last, so the file stays as the sweep chose it.
defaults:
  - dqn_CartPole
  - _self_

algo:
  lr: 0.00033965402163917304       # rl-zoo: 2.3e-3
  target_update_interval: 128      # unchanged (rl-zoo's 10 env steps = one per phase)
  exploration_final_eps: 0.0700090043901101  # rl-zoo: 0.04
  batch_size: 64                   # unchanged
  max_grad_norm: 10.0              # unchanged (SB3's default)
