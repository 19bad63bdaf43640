# @package _global_
# algo=td3_paper on Ant: the paper's protocol, as tuned/td3_Ant.yaml has it.
defaults:
  - td3_Ant
  - _self_
