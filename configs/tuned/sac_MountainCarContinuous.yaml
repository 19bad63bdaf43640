# @package _global_
# MountainCarContinuous-v0: SB3 rl-zoo's SAC setting. Source: rl-baselines3-zoo (DLR-RM,
# commit 22e3ff2) hyperparams/sac.yml, entry "MountainCarContinuous-v0" (marked "Tuned").
# The entry in our keys: learning_rate 3e-4 (SB3's one rate for actor, critics and, unused
# here, the temperature) -> actor_lr, critic_lr, alpha_lr; buffer_size 50000; batch_size 512;
# ent_coef 0.1 (a fixed temperature, not 'auto') -> autotune false, init_alpha 0.1;
# train_freq 32; gradient_steps 32; gamma 0.9999; tau 0.01; learning_starts 0;
# policy_kwargs net_arch [64, 64] -> hidden_sizes (actor and critics); n_timesteps 50000 ->
# total_steps.
# learning_starts 0: SB3 updates from the first phase on (step 32), drawing its 512 samples
# with replacement from the few stored; drlzoo's loop waits until the buffer holds one batch,
# so the first updates come at step 512.
# use_sde True -> use_sde (generalized state-dependent exploration, Raffin et al. 2022;
# nets/actors.py, StateDependentSquashedActor), sde_sample_freq left at SB3's -1 (new acting
# noise as each 32-step collection starts); policy_kwargs log_std_init=-3.67 -> log_std_init,
# the initial log sigma of gSDE's noise matrix.
# Left to SB3's SAC defaults by the entry, and already so in configs/algo/sac.yaml: two critics,
# target update every gradient step, ReLU hidden layers, target_entropy -dim(A) (unused with a
# fixed temperature).
algo:
  use_sde: true
  log_std_init: -3.67
  actor_lr: 0.0003
  critic_lr: 0.0003
  alpha_lr: 0.0003
  buffer_size: 50000
  batch_size: 512
  autotune: false
  init_alpha: 0.1
  train_freq: 32
  gradient_steps: 32
  gamma: 0.9999
  tau: 0.01
  learning_starts: 0
  hidden_sizes: [64, 64]
total_steps: 50000
