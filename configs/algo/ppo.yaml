# PPO: Schulman et al. (2017), "Proximal Policy Optimization Algorithms", arXiv:1707.06347
# (clipped surrogate, Algorithm 1). Values from the paper's MuJoCo setting (Sec. 6.1 and
# Table 3) unless noted; where the paper is silent, SB3's PPO defaults (= OpenAI baselines'
# PPO2 for MuJoCo). Per-env values: configs/tuned/ppo_<Env>.yaml (SB3 rl-zoo).
defaults:
  - /schema/algo/ppo@_here_
  - _self_

name: ppo
num_envs: 1                 # one actor (Table 3's MuJoCo runs; SB3: 1 env by default)
n_steps: 2048               # horizon T = 2048 (Table 3)
batch_size: 64              # minibatch size M = 64 (Table 3). If it does not divide
                            # n_steps * num_envs, SB3's handling: a warning, and each epoch
                            # ends with a smaller minibatch (larger than the rollout: one
                            # minibatch of the whole rollout); < 2 with normalize_advantage
                            # is refused (SB3's assertion)
n_epochs: 10                # K = 10 epochs (Table 3)
lr: 0.0003                  # Adam stepsize 3e-4 (Table 3); Adam eps 1e-5 (baselines/SB3)
lr_schedule: constant       # constant | linear: to 0 at total_steps (rl-zoo's lin_<lr>)
gamma: 0.99                 # discount (Table 3)
gae_lambda: 0.95            # GAE lambda (Table 3)
clip_range: 0.2             # epsilon = 0.2, the best setting of Sec. 6.1 (Table 1)
clip_range_schedule: constant  # constant | linear: to 0 at total_steps (rl-zoo's lin_<x>)
clip_range_vf: null         # value-prediction clipping off (SB3's default; SB3's form when set)
ent_coef: 0.0               # no entropy bonus on MuJoCo (Sec. 6.1; SB3's default)
vf_coef: 0.5                # c_1 (SB3/baselines; the paper's MuJoCo nets share nothing, Sec. 6.1)
max_grad_norm: 0.5          # global gradient-norm clip (SB3/baselines; not in the paper)
target_kl: null             # no KL early stop (SB3's default; 1.5 * target_kl when set)
normalize_advantage: true   # per minibatch (SB3/baselines)
hidden_sizes: [64, 64]      # two hidden layers of 64 units, tanh (Sec. 6.1); separate policy and
                            # value nets (SB3's MlpPolicy); frames: the Nature CNN shared by
                            # policy and value (SB3's CnnPolicy)
activation: tanh            # tanh nonlinearities (Sec. 6.1)
log_std_init: 0.0           # state-independent log-std, initially 0 (SB3's MlpPolicy)
use_sde: false              # gSDE exploration (Raffin et al. 2022); log_std_init is then its noise's
sde_sample_freq: -1         # gSDE: new noise every k steps; -1: at each rollout's start only (SB3)
vector: sync
normalize_obs: false        # SB3's default (rl-zoo's tuned MuJoCo entries turn it on)
normalize_reward: false
ortho_init: true           # orthogonal init, gains sqrt(2) torso, 0.01 policy out, 1 value out (baselines, SB3)
