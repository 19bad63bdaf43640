# A3C: Mnih et al. (2016), "Asynchronous Methods for Deep Reinforcement Learning", ICML
# (asynchronous advantage actor-critic, Sec. 4 and Algorithm S3), with Hogwild worker
# processes sharing the parameters and the RMSProp statistics. Values from the paper's
# Supplementary 8 ("Experimental setup") unless noted. "The authors": what Mnih confirmed
# by e-mail about their implementation (github.com/muupan/async-rl/wiki): RMSProp lr 7e-4,
# epsilon 0.1, alpha 0.99, one set of statistics for pi and V, V's gradient times 0.5, lr
# decayed linearly to 0 (not done here: the lr is constant).
defaults:
  - /schema/algo/a3c@_here_
  - _self_

name: a3c
workers: 16                 # 16 actor-learner threads on one machine (Sec. 5): use your cores
backend: processes          # processes: on this machine (torch.multiprocessing); ray: Ray actors
ray_address: null           # backend=ray: a cluster to join (auto, host:port); null: a local one
num_envs: 1                 # one env per actor-learner (Algorithm S3)
n_steps: 5                  # t_max = 5 steps per update
gamma: 0.99                 # discount
gae_lambda: 1.0             # 1 = the paper's n-step returns
lr: 0.0007                  # the authors' 7e-4 (the paper samples LogUniform(1e-4, 1e-2))
ent_coef: 0.01              # entropy regularisation beta = 0.01
vf_coef: 0.5                # the authors
max_grad_norm: 40.0         # no clipping in the paper; 40 as OpenAI universe-starter-agent's A3C
rms_prop_alpha: 0.99        # RMSProp decay alpha = 0.99, statistics shared (Sec. 4, Suppl. 7)
rms_prop_eps: 0.1           # the authors; outside the square root here (torch), inside in eq. 9
hidden_sizes: [64, 64]      # SB3's MlpPolicy, as A2C (separate policy and value nets, tanh)
                            # Frames: the Nature CNN shared by policy and value, as A2C's (the
                            # paper's Suppl. 8 used the smaller net of Mnih et al. 2013: conv
                            # 16 8x8/4, conv 32 4x4/2, 256 units; not built here)
vector: sync                # unused: each worker is a process with one env
normalize_obs: false
normalize_reward: false     # not supported with workers yet
normalize_advantage: false
ortho_init: true            # as A2C (baselines, SB3); the authors used Torch's default init
log_std_init: 0.0           # Box actions: the Gaussian's initial log-std
use_sde: false              # gSDE: not supported with workers yet
