# @package _global_
# CartPoleNoVel for memory-less DQN: exactly DQN's CartPole values (tuned/dqn_CartPole.yaml),
# so the memory benchmark (benchmarks/memory.py) changes only what the agent observes.
defaults:
  - dqn_CartPole
  - _self_
