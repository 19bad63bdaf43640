# A2C: the synchronous variant of Mnih et al. (2016), "Asynchronous Methods for Deep
# Reinforcement Learning", ICML (advantage actor-critic, Algorithm S3), as in OpenAI
# baselines and SB3. Values from the paper unless noted.
defaults:
  - /schema/algo/a2c@_here_
  - _self_

name: a2c
num_envs: 8                 # parallel actors (the paper: 16 threads; SB3 rl-zoo: 8 envs)
n_steps: 5                  # t_max = 5 steps per actor per update
gamma: 0.99                 # discount
gae_lambda: 1.0             # 1 = the paper's n-step returns
lr: 0.0007                  # 7e-4 (SB3/baselines default, inside the paper's sampled range)
ent_coef: 0.01              # entropy regularisation beta = 0.01
vf_coef: 0.5                # value-loss weight (baselines/SB3)
max_grad_norm: 0.5          # gradient-norm clip (baselines/SB3)
rms_prop_alpha: 0.99        # RMSProp decay alpha = 0.99
rms_prop_eps: 0.00001       # 1e-5 (baselines/SB3)
hidden_sizes: [64, 64]      # SB3's MlpPolicy (separate policy and value nets, tanh); frames:
                            # the Nature CNN shared by policy and value (SB3's CnnPolicy)
vector: sync
normalize_obs: false
normalize_reward: false
normalize_advantage: false
ortho_init: true           # orthogonal init, gains sqrt(2) torso, 0.01 policy out, 1 value out (baselines, SB3)
log_std_init: 0.0           # Box actions: the Gaussian's initial log-std (SB3's MlpPolicy)
use_sde: false              # gSDE exploration (Raffin et al. 2022); log_std_init is then its noise's
sde_sample_freq: -1         # gSDE: new noise every k steps; -1: at each rollout's start only (SB3)
