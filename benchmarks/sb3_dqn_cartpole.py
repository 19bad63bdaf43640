"""Peer reference for the DQN CartPole learning test: SB3's DQN with the same hyperparameters.

    python benchmarks/sb3_dqn_cartpole.py --seeds 0 1 2

Runs stable-baselines3's DQN with SB3 rl-zoo's tuned CartPole-v1 values (those of
``configs/tuned/dqn_CartPole.yaml``) for 50,000 steps per seed, evaluating the greedy policy
over 10 episodes every 5,000 steps on a separate env, as drlzoo does, and writes
``benchmarks/results/sb3_dqn_cartpole.md`` with the final and best evaluations per seed. This
is what "reaches 475 within 50k steps" looks like for the peer library on this machine.
SB3 is a dev/benchmark dependency only; drlzoo itself never imports it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import evaluate_sb3, git_commit, machine

RESULTS = Path(__file__).resolve().parent / "results"


def run(seed: int, steps: int) -> dict:
    import gymnasium as gym
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    eval_env = gym.make("CartPole-v1")
    evals: list[tuple[int, float]] = []

    def evaluate(model: Any) -> float:
        return evaluate_sb3(model, eval_env, 10, seed + 10_000 if not evals else None)

    class Every5k(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % 5000 == 0:
                evals.append((self.num_timesteps, evaluate(self.model)))
            return True

    model = DQN(
        "MlpPolicy", gym.make("CartPole-v1"), learning_rate=2.3e-3, batch_size=64,
        buffer_size=100_000, learning_starts=1000, gamma=0.99, target_update_interval=10,
        train_freq=256, gradient_steps=128, exploration_fraction=0.16,
        exploration_final_eps=0.04, policy_kwargs=dict(net_arch=[256, 256]), seed=seed,
        device="cpu", verbose=0,
    )
    t = time.perf_counter()
    model.learn(total_timesteps=steps, callback=Every5k())
    return {"seed": seed, "evals": evals, "wall_s": round(time.perf_counter() - t, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=50_000)
    args = ap.parse_args()
    import stable_baselines3

    seeds = " ".join(map(str, args.seeds))
    rows = []
    for seed in args.seeds:
        r = run(seed, args.steps)
        rows.append(r)
        print(json.dumps(r), flush=True)
    finals = [r["evals"][-1][1] for r in rows]
    bests = [max(v for _, v in r["evals"]) for r in rows]
    lines = [
        "# SB3 DQN on CartPole-v1, 50k steps (peer reference for the DQN learning test)",
        "",
        f"- command: `python benchmarks/sb3_dqn_cartpole.py --seeds {seeds} --steps {args.steps}`",
        f"- stable-baselines3 {stable_baselines3.__version__}; machine: {machine()}; "
        f"drlzoo commit {git_commit()}",
        "- SB3 rl-zoo's tuned CartPole-v1 DQN values; greedy evaluation, 10 episodes every "
        "5,000 steps on a separate env",
        "",
        "| seed | final eval (50k) | best eval | evals (every 5k) | wall time |",
        "|---|---|---|---|---|",
        *[f"| {r['seed']} | {r['evals'][-1][1]:.1f} | {max(v for _, v in r['evals']):.1f} | "
          f"{', '.join(f'{v:.0f}' for _, v in r['evals'])} | {r['wall_s']:.0f} s |" for r in rows],
        "",
        f"Final: mean {statistics.mean(finals):.1f}; seeds >= 475: "
        f"{sum(f >= 475 for f in finals)}/{len(finals)}. Best: seeds >= 475: "
        f"{sum(b >= 475 for b in bests)}/{len(bests)}.",
        "",
    ]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "sb3_dqn_cartpole.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
