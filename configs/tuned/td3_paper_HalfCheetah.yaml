# @package _global_
# algo=td3_paper on HalfCheetah: the paper's protocol, as tuned/td3_HalfCheetah.yaml has it.
defaults:
  - td3_HalfCheetah
  - _self_
