# Double DQN: van Hasselt, Guez & Silver (2016), "Deep Reinforcement Learning with Double
# Q-learning", AAAI. The paper's comparison keeps all of DQN's hyperparameters and changes
# only the target: the online network selects the next action, the target network values it.
defaults:
  - dqn
  - _self_

name: double_dqn
double: true
