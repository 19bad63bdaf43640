# @package _global_
# CartPole-v1: the same SB3 rl-zoo values as plain DQN (tuned/dqn_CartPole.yaml), including
# its learning rate; the variant's own switches (configs/algo/double_dqn.yaml) stay on.
defaults:
  - dqn_CartPole
