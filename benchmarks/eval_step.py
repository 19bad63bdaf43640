"""An evaluation step of an on-policy agent: the greedy action as the policy's mean against the
same action through the distribution objects, interleaved in one process.

    python benchmarks/eval_step.py                    # PPO HalfCheetah (rl-zoo's tuned 256-256)
    python benchmarks/eval_step.py --spec algo=trpo env=Hopper --episodes 2 --reps 7

The benchmarks evaluate 10 deterministic episodes every 5,000 steps, so on a 1,000-step
MuJoCo task evaluation steps outnumber training steps two to one, and a third of a PPO
HalfCheetah run (py-spy, 2026-12-21) was ``LoopBase.evaluate``. The deterministic action
used to be ``mode(distribution(obs))``: the exp of the log-std and a Normal and an
Independent built only to return their mean. ``policy.greedy`` returns the mean itself, the
same bits (``tests/unit/nets/test_policies.py``). Two variants, each ``--episodes`` episodes
of ``run_episodes`` per rep, the reps alternating, the agent and eval env built as the
trainer builds them (one torch thread):

- ``greedy``: the shipping path (``RolloutActor.act`` → ``policy.greedy``);
- ``distribution``: ``policy.greedy`` replaced by ``mode(distribution(obs))``, the path
  before.

Prints the median microseconds per evaluation step (the env step included) of each, their
ratio, and the env step alone (random actions) as the floor.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine

DEFAULT_SPEC = ["algo=ppo", "env=HalfCheetah"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--spec", nargs="+", default=DEFAULT_SPEC, help="train overrides")
    p.add_argument("--episodes", type=int, default=1, help="episodes per variant and rep")
    p.add_argument("--reps", type=int, default=5)
    args = p.parse_args()

    import torch
    from tests.conftest import train_config

    from drlzoo.loops.evaluation import run_episodes
    from drlzoo.runs.lifecycle import build

    torch.set_num_threads(1)
    device = torch.device("cpu")
    _env, eval_env, agent, _storage = build(train_config(*args.spec, "threads=1"), device)
    policy = agent.policy
    greedy = policy.greedy

    def through_distribution(obs: Any) -> Any:
        return policy.mode(policy.distribution(obs))

    count = [0]
    env_step = eval_env.step

    def counted_step(action: Any) -> Any:
        count[0] += 1
        return env_step(action)

    eval_env.step = counted_step  # type: ignore[method-assign]

    def episodes(act: Any) -> float:
        policy.greedy = act
        count[0] = 0
        t = time.perf_counter()
        run_episodes(agent, eval_env, args.episodes, device)
        return (time.perf_counter() - t) / count[0] * 1e6

    def env_alone(n: int = 1000) -> float:
        eval_env.reset()
        t = time.perf_counter()
        for _ in range(n):
            _obs, _r, term, trunc, _ = env_step(eval_env.action_space.sample())
            if term or trunc:
                eval_env.reset()
        return (time.perf_counter() - t) / n * 1e6

    variants = {"greedy": greedy, "distribution": through_distribution}
    us: dict[str, list[float]] = {k: [] for k in variants}
    episodes(greedy)  # warm-up
    for _ in range(args.reps):
        for name, act in variants.items():
            us[name].append(episodes(act))
    policy.greedy = greedy
    floor = statistics.median(env_alone() for _ in range(3))
    med = {k: statistics.median(v) for k, v in us.items()}
    print(f"machine: {machine()}; commit {git_commit()}; spec {' '.join(args.spec)}; "
          f"{args.episodes} episode(s) x {args.reps} reps per variant, alternating")
    for name, values in us.items():
        print(f"{name:13s} median {med[name]:7.1f} us/step  reps: "
              + ", ".join(f"{x:.0f}" for x in values))
    print(f"greedy / distribution: {med['greedy'] / med['distribution']:.2f}x; "
          f"env alone (random actions): {floor:.1f} us/step")


if __name__ == "__main__":
    main()
