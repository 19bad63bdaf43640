# TD3 with the v1 paper's values: Fujimoto, van Hoof & Meger (2018), Sec. 6.1 and Table 3:
# actor and critics 400-300 ReLU, mini-batch of 100, Adam 10^-3 for both. Everything else is
# algo=td3's (configs/algo/td3.yaml says why its default network, batch and rate differ).
defaults:
  - td3
  - _self_

name: td3_paper
batch_size: 100
hidden_sizes: [400, 300]
actor_lr: 0.001
critic_lr: 0.001
