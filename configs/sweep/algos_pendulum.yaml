# @package _global_
# A grid: TD3, SAC and DDPG on Pendulum-v1, 3 seeds each (9 jobs), the README's example plot:
#   python -m drlzoo.train -m +sweep=algos_pendulum hydra/launcher=joblib
#   python -m drlzoo.plot runs/multirun/<date> --out plots/
hydra:
  sweeper:
    params:
      algo: td3,sac,ddpg
      env: Pendulum
      seed: 0,1,2
