"""``make_env``: one place that turns an ``EnvConfig`` into a seeded Gymnasium env.

Continuous actions are rescaled here, and only here, so that every policy acts in [-1, 1]
(docs/architecture.md, principle 6); the replay buffer stores the [-1, 1] actions.
"""

from __future__ import annotations

import difflib
import importlib
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import load_env_creator

from drlzoo.envs.atari import atari_make_kwargs, is_atari, register_atari_envs, wrap_atari
from drlzoo.envs.partial import Flicker, MaskObservation, stack_vector_observations
from drlzoo.envs.vector import SameStepSyncVectorEnv
from drlzoo.errors import ConfigError


def import_env_modules(modules: list[str]) -> None:
    """Import user modules that register environments (``env.imports=[pkg.module]``)."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise ConfigError(f"env.imports: cannot import module {name!r}: {e}") from None


def _check_registered(env_id: str) -> None:
    if env_id in gym.registry:
        return
    close = difflib.get_close_matches(env_id, list(gym.registry), n=3, cutoff=0.6)
    hint = f" Did you mean: {', '.join(close)}?" if close else ""
    raise ConfigError(
        f"env.id={env_id!r} is not a registered Gymnasium environment.{hint} "
        "If your package registers it, pass env.imports=[your.module]."
    )


def _check_render_mode(env_id: str, render_mode: str) -> None:
    """Refuse a render mode the env's class does not declare in its metadata: ``gym.make``
    only warns, and the env then fails at its first ``render()``. An entry point without
    metadata declares nothing, so it is let through (``gym.make`` does the same)."""
    entry_point = gym.spec(env_id).entry_point
    creator = load_env_creator(entry_point) if isinstance(entry_point, str) else entry_point
    modes = getattr(creator, "metadata", {}).get("render_modes")
    if modes is not None and render_mode not in modes:
        raise ConfigError(
            f"env.id={env_id!r} cannot render with render_mode={render_mode!r} "
            f"(its render modes: {', '.join(modes) or 'none'})"
        )


def make_env(
    env_cfg: Any, seed: int, render_mode: str | None = None, training: bool = True
) -> gym.Env:
    """Build, wrap and seed one environment. ``seed`` seeds its first reset and its spaces.
    ``render_mode`` (e.g. ``"rgb_array"`` for ``drlzoo.evaluate video=true``) is passed to
    ``gym.make``; training envs leave it None.

    Atari ids (``ALE/<Game>-v5``) get the DQN preprocessing of ``envs/atari.py``;
    ``training=False`` (evaluation envs) leaves out episodic life and reward clipping, so
    evaluation returns are game scores.
    """
    import_env_modules(list(env_cfg.imports))
    atari = is_atari(env_cfg.id)
    if atari:
        register_atari_envs()
    _check_registered(env_cfg.id)
    kwargs = {**atari_make_kwargs(env_cfg.id), **env_cfg.kwargs} if atari else dict(
        env_cfg.kwargs
    )
    if env_cfg.max_episode_steps is not None and not atari:
        kwargs["max_episode_steps"] = env_cfg.max_episode_steps
    if render_mode is not None:
        _check_render_mode(env_cfg.id, render_mode)
        kwargs["render_mode"] = render_mode
    try:
        env = gym.make(env_cfg.id, **kwargs)
    except gym.error.DependencyNotInstalled as e:
        raise ConfigError(f"env.id={env_cfg.id!r} needs a missing dependency: {e}") from None
    except TypeError as e:
        raise ConfigError(f"env.kwargs rejected by {env_cfg.id}: {e}") from None
    if atari:
        if env_cfg.mask_obs:
            raise ConfigError(f"env.mask_obs needs a flat (vector) observation space; "
                              f"{env_cfg.id} observes frames (use env.flicker instead)")
        # The time limit counts agent steps, so it goes inside the frame-skipping wrappers.
        env = wrap_atari(env, training, frame_stack=env_cfg.frame_stack or 4,
                         max_episode_steps=env_cfg.max_episode_steps, flicker=env_cfg.flicker)
    else:
        # Partial observability: mask, then flicker, then stack what the agent saw.
        if env_cfg.mask_obs:
            env = MaskObservation(env, list(env_cfg.mask_obs), env_cfg.id)
        if env_cfg.flicker > 0:
            env = Flicker(env, env_cfg.flicker)
        if env_cfg.frame_stack is not None and env_cfg.frame_stack > 1:
            env = stack_vector_observations(env, env_cfg.frame_stack)
    space = env.action_space
    if isinstance(space, gym.spaces.Box):
        if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
            raise ConfigError(f"{env_cfg.id} has an unbounded action space {space}")
        if not (np.all(space.low == -1.0) and np.all(space.high == 1.0)):
            ones = np.ones(space.shape, dtype=np.float32)
            env = gym.wrappers.RescaleAction(env, -ones, ones)
    env.action_space.seed(seed)
    env.observation_space.seed(seed)
    return env


def make_vector_env(env_cfg: Any, num_envs: int, seed: int, vector: str = "sync") -> Any:
    """``num_envs`` copies of ``make_env`` in a Gymnasium vector env with SAME_STEP autoreset
    (every step is a real transition; a finished episode's last observation is in
    ``infos["final_obs"]``). Copy ``i`` is seeded with ``seed + i``. ``vector=async`` runs
    each copy in its own process (``algo.vector`` is checked by its config: sync or async)."""
    fns = [lambda i=i: make_env(env_cfg, seed + i) for i in range(num_envs)]
    mode = gym.vector.AutoresetMode.SAME_STEP
    if vector == "async":
        return gym.vector.AsyncVectorEnv(fns, autoreset_mode=mode)
    return SameStepSyncVectorEnv(fns)  # SyncVectorEnv less the per-step infos (envs/vector.py)


def env_state(env: Any) -> Any:
    """See ``_single_env_state``; a SyncVectorEnv gives one state per copy. An
    AsyncVectorEnv's copies live in other processes: their RNGs are not saved (a resume
    then reseeds them), so only sync vector envs resume exactly."""
    if isinstance(env, gym.vector.SyncVectorEnv):
        return {"copies": [_single_env_state(e) for e in env.envs]}
    if isinstance(env, gym.vector.VectorEnv):
        return {"copies": None}
    return _single_env_state(env)


def load_env_state(env: Any, state: Any) -> None:
    if isinstance(env, gym.vector.VectorEnv):
        if isinstance(env, gym.vector.SyncVectorEnv) and state["copies"] is not None:
            for e, s in zip(env.envs, state["copies"], strict=True):
                _load_single_env_state(e, s)
        return
    _load_single_env_state(env, state)


def _single_env_state(env: gym.Env) -> dict[str, Any]:
    """What a resumed run needs to continue an env's randomness: the env's own RNG (initial
    states on reset), its action space's RNG (the random warm-up actions), and the
    ``state_dict()`` of any wrapper that keeps statistics (e.g. observation normalisation).

    The simulator's mid-episode state is not saved: a resumed run starts a fresh episode,
    and the run that wrote the checkpoint does the same (see ``loops/off_policy.py``).
    """
    wrappers: list[dict[str, Any]] = []
    e: Any = env
    while isinstance(e, gym.Wrapper):
        wrappers.append(e.state_dict() if hasattr(e, "state_dict") else {})
        e = e.env
    return {
        "np_random": generator_state(env.unwrapped.np_random),
        "action_space": generator_state(env.action_space.np_random),
        "wrappers": wrappers,
    }


def _load_single_env_state(env: gym.Env, state: dict[str, Any]) -> None:
    env.unwrapped.np_random = make_numpy_generator(state["np_random"])
    env.action_space.np_random.bit_generator.state = state["action_space"]
    e: Any = env
    for wrapper_state in state["wrappers"]:
        if wrapper_state:
            e.load_state_dict(wrapper_state)
        e = e.env


def generator_state(gen: np.random.Generator) -> dict[str, Any]:
    """State of a numpy ``Generator`` (e.g. an env's ``np_random``): a dict of ints and str."""
    return dict(gen.bit_generator.state)


def make_numpy_generator(state: dict[str, Any]) -> np.random.Generator:
    """A ``Generator`` that continues exactly where ``generator_state`` left off."""
    bit_generator = getattr(np.random, state["bit_generator"])()
    bit_generator.state = state
    return np.random.Generator(bit_generator)
