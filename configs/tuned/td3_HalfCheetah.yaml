# @package _global_
# TD3 paper (Sec. 6.1): 10000 steps of pure exploration on the "stable length" tasks
# HalfCheetah and Ant, 1000 on the others; the paper's DDPG re-run uses the same protocol.
# And the paper's network, batch and learning rate (Table 3), which algo=td3 had as its
# defaults when the README's TD3 HalfCheetah results were run: they stay reproducible with no
# overrides (configs/algo/td3.yaml says why its own defaults changed).
algo:
  learning_starts: 10000
  batch_size: 100
  hidden_sizes: [400, 300]
  actor_lr: 0.001
  critic_lr: 0.001
