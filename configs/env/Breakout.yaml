# Atari Breakout (ALE v5) with the DQN preprocessing of src/drlzoo/envs/atari.py: no-op reset,
# frame skip 4 with max-pooling, 84x84 grey, episodic life and reward clipping for training,
# 4-frame stack. Needs the [atari] extra. Any other game: env.id=ALE/<Game>-v5.
id: ALE/Breakout-v5
imports: []
max_episode_steps: null     # in agent steps; null keeps the emulator's 108,000-frame limit
kwargs:
  # No sticky actions, as in the Nature DQN protocol; 0.25 is Machado et al. (2018)'s.
  repeat_action_probability: 0.0
