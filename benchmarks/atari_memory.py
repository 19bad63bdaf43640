"""Memory of a full 1M-transition Atari replay buffer (the Nature DQN's size).

    python benchmarks/atari_memory.py [--env ALE/Pong-v5] [--capacity 1000000]

Records a few thousand steps of the real wrapped env (random actions, training
preprocessing), then adds them to a ``FrameStackReplayBuffer`` over and over until every slot
of the ring has been written (each pass starts a new episode, as after a reset). Reports the
bytes per transition of the preallocated storage, the process's resident set size (VmRSS)
before allocation, after allocation and after filling, the time per ``add`` and per
``sample(32)``, and, for comparison, the bytes per transition of Stable-Baselines3's
``ReplayBuffer`` for the same observation space, with and without
``optimize_memory_usage=True`` (measured on a small SB3 buffer: its arrays scale linearly).
Writes ``benchmarks/results/atari_memory.md``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common import git_commit, machine


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def sb3_bytes_per_transition(obs_space: object, act_space: object, optimize: bool) -> float:
    """Bytes per transition of SB3's ReplayBuffer, from the arrays it allocates."""
    from stable_baselines3.common.buffers import ReplayBuffer as SB3ReplayBuffer

    n = 1000
    buf = SB3ReplayBuffer(
        n, obs_space, act_space, device="cpu",  # type: ignore[arg-type]
        optimize_memory_usage=optimize, handle_timeout_termination=not optimize,
    )
    arrays = [buf.observations, buf.actions, buf.rewards, buf.dones, buf.timeouts]
    if not optimize:
        arrays.append(buf.next_observations)
    return sum(a.nbytes for a in arrays) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="ALE/Pong-v5")
    ap.add_argument("--capacity", type=int, default=1_000_000)
    ap.add_argument("--record-steps", type=int, default=3000)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = ap.parse_args()
    torch.set_num_threads(1)

    import gymnasium as gym

    from drlzoo.buffers.frames import FrameStackReplayBuffer
    from drlzoo.envs.atari import atari_make_kwargs, register_atari_envs, wrap_atari

    register_atari_envs()
    env = wrap_atari(gym.make(args.env, **atari_make_kwargs(args.env)), training=True)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    stream = []  # obs of a step is the previous step's next_obs array: no extra memory
    for _ in range(args.record_steps):
        action = int(env.action_space.sample())
        next_obs, reward, terminated, truncated, _ = env.step(action)
        stream.append((obs, action, float(reward), next_obs, bool(terminated), bool(truncated)))
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
    obs_space, act_space = env.observation_space, env.action_space
    obs_shape = tuple(int(d) for d in obs_space.shape or ())
    env.close()

    rss_before = rss_bytes()
    buf = FrameStackReplayBuffer(args.capacity, obs_shape=obs_shape)
    rss_alloc = rss_bytes()
    t0 = time.perf_counter()
    adds = 0
    while buf.filled < buf.capacity:
        for step in stream:
            buf.add(*step)
            adds += 1
            if buf.filled == buf.capacity:
                break
        buf.end_episode()  # the next pass starts a new episode (its obs is a reset obs)
    add_us = (time.perf_counter() - t0) / adds * 1e6
    rss_full = rss_bytes()
    for _ in range(20):
        buf.sample(32)
    t0 = time.perf_counter()
    for _ in range(200):
        batch = buf.sample(32)
    sample_us = (time.perf_counter() - t0) / 200 * 1e6
    assert batch.obs.shape == (32, *obs_shape)

    ours = buf.nbytes_per_transition()
    sb3_opt = sb3_bytes_per_transition(obs_space, act_space, optimize=True)
    sb3_plain = sb3_bytes_per_transition(obs_space, act_space, optimize=False)
    gib = 2**30
    cap = args.capacity
    rows = [
        ("drlzoo FrameStackReplayBuffer (each frame once)", ours),
        ("SB3 ReplayBuffer, optimize_memory_usage=True (obs stack once)", sb3_opt),
        ("SB3 ReplayBuffer, default (obs and next_obs stacks)", sb3_plain),
    ]
    lines = [
        "# Atari replay memory: 1M transitions of stacked frames",
        "",
        f"- command: `python benchmarks/atari_memory.py --env {args.env} "
        f"--capacity {cap}`",
        f"- machine: {machine()}",
        f"- commit: {git_commit()}",
        f"- observation: {obs_space}, action: {act_space}",
        f"- filled from {args.record_steps} recorded steps of the real wrapped env "
        f"(random actions, training preprocessing), added {adds:,} times "
        f"until all {cap:,} slots were written; sampleable transitions: {len(buf):,}",
        "",
        "| buffer | bytes / transition | for the capacity |",
        "|---|---|---|",
        *(f"| {name} | {b:,.0f} | {b * cap / gib:.2f} GiB |" for name, b in rows),
        "",
        "Bytes per transition = all preallocated storage / capacity (SB3: its arrays, measured",
        "on a 1,000-transition SB3 buffer; 4x84x84 uint8 = 28,224 bytes per stacked obs).",
        "",
        "| resident set size (VmRSS) | GiB |",
        "|---|---|",
        f"| before allocation (recorded stream, torch, the env's libraries) | "
        f"{rss_before / gib:.2f} |",
        f"| after allocation (frames are `torch.empty`: pages not touched yet) | "
        f"{rss_alloc / gib:.2f} |",
        f"| after filling every slot | {rss_full / gib:.2f} |",
        f"| growth from filling / storage | {(rss_full - rss_before) / gib:.2f} / "
        f"{ours * cap / gib:.2f} |",
        "",
        f"- add: {add_us:.1f} us per transition (one 84x84 frame copy + bookkeeping)",
        f"- sample(32): {sample_us:.0f} us (rebuilds 2 x 32 stacks of 4 frames, 1 torch thread)",
        "",
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "atari_memory.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
