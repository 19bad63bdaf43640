# TD3: Fujimoto, van Hoof & Meger (2018), "Addressing Function Approximation Error in
# Actor-Critic Methods", ICML. The algorithm's values are the paper's (Sec. 6.1 and Table 3);
# network, batch and learning rate are those of the author's current reference code
# (github.com/sfujimoto/TD3, TD3.py and main.py: 256-256, batch 256, Adam 3e-4), which
# replaced the paper's 400-300, batch 100, 1e-3. Those live on as the preset algo=td3_paper.
# Why (benchmarks/td3_defaults.py, results/td3_defaults_50k.md: InvertedPendulum,
# InvertedDoublePendulum, Reacher, Hopper v5, 50k steps, seeds 0-2, everything else equal;
# final evaluations, paper's values against current ones):
#   InvertedPendulum        1000 x3                    1000 x3
#   InvertedDoublePendulum  20.2, 9325.6, 3433.0       9357.6, 9335.2, 9359.7
#   Reacher                 -3.8, -4.7, -3.2           -4.8, -5.8, -4.1
#   Hopper                  850.2, 224.7, 243.0        293.3, 187.0, 258.5
# The paper's values failed InvertedDoublePendulum outright on seed 0 (the actor saturates
# at the action bound) and fell from 9359 to 3433 on seed 2; the current values' worst
# result anywhere is a near miss (Reacher -5.8 against the stated -5), and their spread over
# seeds is far smaller on InvertedDoublePendulum (13.5 against 4707.5) and Hopper (54.2
# against 356.0), about the same on Reacher (0.9 against 0.7). The paper's values are ahead
# on Reacher (3/3 seeds reach -5, 2/3 here) and on Hopper's mean (439 against 246; neither
# reaches 1000 in 50k steps to stay).
# Robust is the current values. An issue had already seen the paper's values fail one of
# two seeds on a MuJoCo task (final 22) where the current ones and SB3 solved both.
# The README's HalfCheetah and Ant results used the paper's values: tuned/td3_HalfCheetah
# and td3_Ant.yaml keep them; the zoo's tuned files (tuned/td3_Hopper.yaml, ...) set their own.
defaults:
  - /schema/algo/td3@_here_
  - _self_

name: td3
learning_starts: 1000       # random-action steps: 1000; 10000 on HalfCheetah and Ant (tuned/)
batch_size: 256             # reference code (paper: 100)
buffer_size: 1000000        # replay buffer of 10^6
gamma: 0.99                 # discount
tau: 0.005                  # target update rate
train_freq: 1               # one training iteration per env step
gradient_steps: 1
hidden_sizes: [256, 256]    # actor and critics, ReLU; reference code (paper: 400-300)
actor_lr: 0.0003            # Adam 3e-4 for actor and critics; reference code (paper: 10^-3)
critic_lr: 0.0003
exploration_noise: 0.1      # N(0, 0.1) exploration noise (the OU process's sigma with noise=ou)
noise: gaussian             # uncorrelated Gaussian (Sec. 6.1: OU noise gave no benefit); or ou
ou_theta: 0.15              # OU mean reversion with noise=ou (DDPG's theta)
policy_noise: 0.2           # target policy smoothing sigma~ = 0.2
noise_clip: 0.5             # ... clipped to (-0.5, 0.5)
policy_delay: 2             # actor and targets updated every d = 2 critic updates
