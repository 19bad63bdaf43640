# @package _global_
# Five seeds of whatever algo/env the command names (Henderson et al. 2018 argue for
# several seeds before any comparison):
#   python -m drlzoo.train -m +sweep=seeds algo=td3 env=Pendulum
# Add hydra/launcher=joblib to run them in parallel on this machine.
hydra:
  sweeper:
    params:
      seed: 0,1,2,3,4
