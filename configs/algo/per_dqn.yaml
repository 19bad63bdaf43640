# Prioritized replay DQN: Schaul et al. (2016), "Prioritized Experience Replay", ICLR.
# Proportional variant on top of Double DQN (the paper's baseline), Sec. 6 and Table 4.
defaults:
  - dqn
  - _self_

name: per_dqn
prioritized: true
double: true                  # the paper builds on Double DQN
per_alpha: 0.6                # proportional prioritization: alpha = 0.6
per_beta0: 0.4                # importance-sampling exponent beta_0 = 0.4, annealed to 1
per_eps: 0.000001             # small constant keeping every priority > 0
lr: 0.0000625                 # step size reduced by a factor of 4 from DQN's 2.5e-4
