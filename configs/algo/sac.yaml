# SAC: Haarnoja et al. (2018), "Soft Actor-Critic Algorithms and Applications", arXiv:1812.05905
# (twin Q, no value network, automatic entropy tuning). Values from its Table 1 unless noted.
defaults:
  - /schema/algo/sac@_here_
  - _self_

name: sac
learning_starts: 10000      # not in the paper: the MuJoCo warm-up of SB3 rl-zoo and Tianshou
batch_size: 256             # mini-batch 256
buffer_size: 1000000        # replay pool 10^6
gamma: 0.99                 # discount
tau: 0.005                  # target smoothing coefficient
train_freq: 1               # target update interval 1, one gradient step per env step
gradient_steps: 1
hidden_sizes: [256, 256]    # 2 hidden layers of 256 units
actor_lr: 0.0003            # Adam 3e-4 for policy, critics and temperature
critic_lr: 0.0003
alpha_lr: 0.0003
autotune: true              # learn the temperature alpha (Sec. 5, eq. 18)
init_alpha: 1.0             # initial temperature (the authors' softlearning code)
target_entropy: null        # null = -dim(A), the paper's heuristic
use_sde: false              # gSDE exploration (Raffin et al. 2022; SB3's use_sde) instead of
                            # the paper's independent per-step sampling
sde_sample_freq: -1         # gSDE: new acting noise every k steps; -1: every train_freq steps
log_std_init: -3.0          # gSDE: initial log sigma of its noise matrix (SB3's SAC default)
