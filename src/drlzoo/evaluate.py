"""``python -m drlzoo.evaluate run=<run dir> episodes=N [checkpoint=best] [video=true]``: load
a run's checkpoint and report the mean ± std return over N episodes of its deterministic
policy (epsilon-greedy where the run's ``eval.epsilon`` is above 0: Atari's env configs set
0.05, Nature DQN's).

Arguments are ``key=value`` like the trainer's: ``run`` (required), ``episodes`` (10),
``seed`` (evaluation env seed, default: the run's seed + 20000), ``epsilon`` (probability of
a uniformly random action, default: the run's ``eval.epsilon``), ``device`` (cpu),
``checkpoint`` (``last``, the default: ``<run>/checkpoints/last.pt``; ``best``: the policy of
the run's best evaluation, ``<run>/checkpoints/best.pt``; or the path of a ``.pt`` file;
loaded by ``drlzoo.policy``, as ``drlzoo.load`` does), ``imports`` (the modules
that register the run's env, if its config names any: they are never imported because a
checkpoint names them), ``video`` (false; true records every episode as an MP4,
``<run>/videos/<YYYY-mm-dd_HH-MM-SS>/eval-episode-<i>.mp4``, with Gymnasium's
``RecordVideo``; needs ``moviepy``; on Linux MuJoCo then renders headless with
``MUJOCO_GL=egl`` unless ``MUJOCO_GL`` is set).
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from omegaconf import MISSING

from drlzoo.cli import parse_key_values
from drlzoo.config import eval_env_config
from drlzoo.envs import make_env
from drlzoo.errors import DrlzooError
from drlzoo.loops.evaluation import run_episodes
from drlzoo.policy import EVAL_SEED_OFFSET, Policy, checkpoint_file


@dataclass
class EvaluateConfig:
    run: str = MISSING
    episodes: int = 10
    seed: int | None = None
    epsilon: float | None = None  # random-action probability; None: the run's eval.epsilon
    device: str = "cpu"
    checkpoint: str = "last"  # last | best | the path of a .pt file
    video: bool = False  # record every episode as an MP4 under <run>/videos/<timestamp>/
    # Modules that register the run's env. Those a checkpoint names are imported only when
    # named here too: a run dir from someone else must run nothing.
    imports: list[str] | None = None


@dataclass
class EvaluateResult:
    mean: float
    std: float
    episodes: int
    video_dir: Path | None = None  # where the MP4s are (video=true)
    epsilon: float = 0.0  # the random-action probability the episodes used


# The Atari 2600 draws 60 frames per second; one agent step spans frame_skip of them.
ATARI_FRAMES_PER_SECOND = 60
VIDEO_PREFIX = "eval"


def parse_args(argv: list[str]) -> EvaluateConfig:
    cfg = parse_key_values(EvaluateConfig, argv, "drlzoo.evaluate", __doc__)
    if cfg.episodes <= 0:
        raise DrlzooError(f"episodes must be a positive integer, got {cfg.episodes}")
    if cfg.epsilon is not None and not 0.0 <= cfg.epsilon <= 1.0:
        raise DrlzooError(f"epsilon must lie in [0, 1], got {cfg.epsilon}")
    return cfg


def _check_video_dependency() -> None:
    """RecordVideo writes its MP4s with moviepy, and only imports it at the end of the first
    episode; fail before any episode runs instead."""
    try:
        import moviepy.video.io.ImageSequenceClip  # noqa: F401
    except ImportError as e:
        raise DrlzooError(
            f"video=true needs moviepy ({e}): pip install 'drlzoo[video]' "
            "(or: pip install moviepy)"
        ) from None


def new_video_dir(run_dir: Path) -> Path:
    """A fresh ``<run>/videos/<YYYY-mm-dd_HH-MM-SS>[_<k>]/``, created here (``mkdir`` without
    ``exist_ok``) so that a second evaluation, even one in the same second, never overwrites
    the videos of a first."""
    base = run_dir / "videos" / time.strftime("%Y-%m-%d_%H-%M-%S")
    base.parent.mkdir(parents=True, exist_ok=True)
    for k in range(1, 1000):
        path = base if k == 1 else base.with_name(f"{base.name}_{k}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise DrlzooError(f"cannot create a new video dir next to {base}")


def real_time_fps(env: gym.Env) -> int | None:
    """Frames per second for real-time playback, where the env's ``render_fps`` is not it:
    our Atari envs skip frames in ``AtariPreprocessing`` (one video frame per agent step),
    while ALE's metadata describes the emulator's own frames. None: use ``render_fps``
    (MuJoCo's is 1 / dt, one frame per env step)."""
    e: gym.Env = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, gym.wrappers.AtariPreprocessing):
            return max(1, ATARI_FRAMES_PER_SECOND // e.frame_skip)
        e = e.env
    return None


def record_video(env: gym.Env, env_id: str, folder: Path, seed: int) -> gym.Env:
    """Wrap an ``rgb_array`` env in ``RecordVideo`` (every episode) after one test frame, so
    that an env or a machine that cannot render fails here, with one line, not mid-episode.
    The test reset is seeded like the first evaluation episode, which reseeds it again, so
    the episodes are the same as without video."""
    if env.render_mode != "rgb_array":
        raise DrlzooError(f"video=true: {env_id} does not render rgb_array frames")
    try:
        env.reset(seed=seed)
        frame = env.render()
    except Exception as e:  # GL context, missing libraries, an env's own render bug
        hint = ""
        if "mujoco" in sys.modules:
            hint = (f" (MUJOCO_GL={os.environ.get('MUJOCO_GL')}; headless machines need "
                    "MUJOCO_GL=egl, or osmesa for software rendering)")
        first = (str(e).splitlines() or [""])[0]
        raise DrlzooError(f"video=true: cannot render {env_id}: "
                          f"{type(e).__name__}: {first}{hint}") from None
    if not (isinstance(frame, np.ndarray) and frame.ndim == 3):
        raise DrlzooError(f"video=true: {env_id}'s render() gave no RGB frame ({type(frame)})")
    with warnings.catch_warnings():
        # new_video_dir made the folder (so no other evaluation takes it); it is empty.
        warnings.filterwarnings("ignore", message=".*Overwriting existing videos")
        return gym.wrappers.RecordVideo(
            env, str(folder), episode_trigger=lambda _: True, name_prefix=VIDEO_PREFIX,
            fps=real_time_fps(env),
        )


def evaluate(args: EvaluateConfig) -> EvaluateResult:
    """Mean and std return of the checkpoint's policy, deterministic or epsilon-greedy (and
    its videos)."""
    run_dir = Path(args.run)
    path = checkpoint_file(run_dir, args.checkpoint)
    if args.video:
        _check_video_dependency()
        if sys.platform.startswith("linux"):
            # MuJoCo reads MUJOCO_GL when it is imported (loading the policy imports it):
            # without a display only EGL (GPU or Mesa) or OSMesa can render, and EGL is the
            # fast one. macOS and Windows have no EGL backend (MuJoCo refuses the value).
            os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        policy = Policy.from_file(path, device=args.device, imports=args.imports,
                                  how="add imports=[...] to the command")
        tc = policy.config
        seed = tc.seed + EVAL_SEED_OFFSET if args.seed is None else args.seed
        epsilon = tc.eval.epsilon if args.epsilon is None else args.epsilon
        # The env the agent was trained on, in its [-1, 1] actions: run_episodes acts with
        # the agent itself, as the evaluations during training do.
        env = make_env(eval_env_config(tc), seed, render_mode="rgb_array" if args.video else None,
                       training=False)
    except RuntimeError as e:
        if "MUJOCO_GL" not in str(e):
            raise
        raise DrlzooError(str(e)) from None  # MuJoCo's own check of the variable, one line
    video_dir = None
    try:
        if args.video:
            video_dir = new_video_dir(run_dir)
            env = record_video(env, tc.env.id, video_dir, seed)
        returns = run_episodes(policy.agent, env, args.episodes, policy.device, seed=seed,
                               epsilon=epsilon)
    finally:
        env.close()  # RecordVideo writes the last episode's MP4 here
        if video_dir is not None and not any(video_dir.iterdir()):
            video_dir.rmdir()  # refused before the first episode: leave no empty folder
    return EvaluateResult(float(returns.mean()), float(returns.std()), args.episodes, video_dir,
                          epsilon)


def main(argv: list[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        result = evaluate(args)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(2)
    policy = ("deterministic" if result.epsilon == 0
              else f"epsilon-greedy (epsilon={result.epsilon:g})")
    print(f"return: {result.mean:.2f} ± {result.std:.2f} over {result.episodes} {policy} "
          f"episodes ({args.run})")
    if result.video_dir is not None:
        print(f"videos: {result.video_dir} ({result.episodes} MP4s, {VIDEO_PREFIX}-episode-*)")


if __name__ == "__main__":
    main()
