# @package _global_
# A2C on Breakout: the same Atari settings as Pong (SB3 rl-zoo has one entry for all games).
defaults:
  - a2c_Pong
