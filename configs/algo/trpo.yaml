# TRPO: Schulman et al. (2015), "Trust Region Policy Optimization", ICML (single path).
# Values from the paper unless noted; the value function and GAE follow Schulman et al.
# (2016) and SB3-contrib's TRPO.
defaults:
  - /schema/algo/trpo@_here_
  - _self_

name: trpo
num_envs: 1                 # single-path sampling
n_steps: 2048               # steps per update (SB3-contrib; the paper: 50,000 for MuJoCo)
gamma: 0.99                 # discount
gae_lambda: 0.95            # GAE(lambda) (SB3-contrib; GAE paper: 0.96-0.99)
max_kl: 0.01                # trust-region radius delta = 0.01
cg_iters: 10                # 10 conjugate-gradient iterations (Appendix C)
cg_damping: 0.1             # SB3-contrib / Spinning Up
line_search_shrink: 0.8     # backtracking factor (SB3-contrib)
line_search_max_backtracks: 10
vf_lr: 0.001                # value function's Adam (SB3-contrib)
vf_epochs: 10               # value-function passes per update (SB3-contrib n_critic_updates)
vf_batch_size: 128
hidden_sizes: [64, 64]
vector: sync
normalize_obs: false
normalize_reward: false
normalize_advantage: true   # SB3-contrib
ortho_init: true           # orthogonal init, gains sqrt(2) torso, 0.01 policy out, 1 value out (baselines, SB3)
log_std_init: 0.0           # Box actions: the Gaussian's initial log-std (SB3's MlpPolicy)
use_sde: false              # gSDE exploration (Raffin et al. 2022); log_std_init is then its noise's
sde_sample_freq: -1         # gSDE: new noise every k steps; -1: at each rollout's start only (SB3)
