# Dueling DQN: Wang et al. (2016), "Dueling Network Architectures for Deep Reinforcement
# Learning", ICML. Value and advantage streams combined by eq. 9 (mean-subtracted), trained
# with the Double DQN target and gradients clipped to norm 10, as in the paper (Sec. 4.2).
defaults:
  - dqn
  - _self_

name: dueling_dqn
dueling: true
double: true                  # the paper's agent learns with Double DQN targets
max_grad_norm: 10.0           # "we clip the gradients to have their norm less than or equal to 10"
lr: 0.0000625                 # learning rate 6.25e-5 (Adam, Sec. 4.2)
