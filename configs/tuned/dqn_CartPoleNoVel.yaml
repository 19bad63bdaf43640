# @package _global_
# CartPoleNoVel for memory-less DQN: DQN's CartPole values (tuned/dqn_CartPole.yaml) with the
# running observation normalisation DRQN uses here (tuned/drqn_CartPoleNoVel.yaml), so the
# memory benchmark (benchmarks/memory.py) changes only what the agent can remember.
defaults:
  - dqn_CartPole
  - _self_

algo:
  normalize_obs: true
