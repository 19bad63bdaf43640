# @package _global_
# PPO on Breakout: the same Atari settings as Pong (SB3 rl-zoo has one entry for all games).
defaults:
  - ppo_Pong
