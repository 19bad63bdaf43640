"""SB3 rl-zoo's own training command on this machine, several seeds, next to the matrix.

    python benchmarks/rlzoo_here.py --algos dqn --envs CartPole Acrobot MountainCar --seeds 0 1 2
    python benchmarks/rlzoo_here.py --algos ppo trpo --envs MountainCarContinuous
    python benchmarks/rlzoo_here.py --report              # rewrite the report, no training

rl-zoo's published number (``benchmark.md``) is one trained agent per pair. When a pair of
``benchmarks/matrix.py`` misses it, the question is whether drlzoo learns less than SB3 with
the same setting, or whether the published agent is one good seed of a setting that varies
more than one row shows. This runs rl-zoo itself, unchanged, to answer it:

- each (algo, env, seed) is ``python -m rl_zoo3.train --algo <algo> --env <EnvId> --seed <k>``
  with rl-zoo's own hyperparameter file (the installed ``rl_zoo3`` package's
  ``hyperparams/<algo>.yml``; each run's JSON keeps the entry it used) and its
  ``n_timesteps``, one torch thread, in the interpreter ``--python`` (default
  ``$DRLZOO_RLZOO_PYTHON``, else this one): a separate environment holding ``rl_zoo3``;
- rl-zoo's EvalCallback evaluates every ``--eval-every`` steps (10 deterministic episodes), as
  drlzoo's trainer does, so both curves have the same points;
- the score is the final model, the one rl-zoo's ``benchmark.py`` scores (its ``enjoy.py``
  loads the last model unless ``--load-best``), evaluated with drlzoo's protocol here: 10
  deterministic episodes on a separate env, VecNormalize statistics frozen
  (``common.evaluate_sb3``).

A seed's JSON goes to ``benchmarks/results/rlzoo_here/<algo>_<Env>_seed<k>.json`` and the
report ``rlzoo_here.md`` is rewritten; ``matrix.py``'s report shows the median next to
drlzoo's. Seeds whose JSON exists are skipped; a seed cut off is trained again from the
start (rl-zoo has no exact resume; these runs take minutes). Training needs ``rl_zoo3`` in
``--python``; the evaluation, this script, needs stable-baselines3 (and sb3-contrib for TRPO)
of the same version in this interpreter. Neither is imported by drlzoo.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import evaluate_sb3, git_commit, machine

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"
NAME = "rlzoo_here"
# drlzoo's env names (configs/env/) -> the Gymnasium ids rl-zoo's files are keyed by.
ENV_IDS = {"CartPole": "CartPole-v1", "Acrobot": "Acrobot-v1", "MountainCar": "MountainCar-v0",
           "Pendulum": "Pendulum-v1", "MountainCarContinuous": "MountainCarContinuous-v0"}
ALGOS = ("a2c", "ddpg", "dqn", "ppo", "sac", "td3", "trpo")
DEFAULT_PYTHON = os.environ.get("DRLZOO_RLZOO_PYTHON", sys.executable)


def run_dir(runs_root: Path, algo: str, env: str, seed: int) -> Path:
    return runs_root / f"{algo}_{env}_seed{seed}"


def experiment_dir(folder: Path, algo: str, env: str) -> Path:
    """rl-zoo's ``<folder>/<algo>/<EnvId>_<n>/`` of a run (a fresh folder holds one)."""
    found = sorted((folder / algo).glob(f"{ENV_IDS[env]}_*"))
    if len(found) != 1:
        raise FileNotFoundError(f"expected one rl-zoo experiment under {folder / algo}, "
                                f"found {[p.name for p in found]}")
    return found[0]


def callback_curve(exp: Path) -> list[tuple[int, float]]:
    """rl-zoo's EvalCallback curve, ``(env step, mean return)``, from ``evaluations.npz``."""
    import numpy as np

    data = np.load(exp / "evaluations.npz")
    return [(int(t), float(np.mean(r))) for t, r in zip(data["timesteps"], data["results"],
                                                         strict=True)]


def final_eval(exp: Path, algo: str, env: str, seed: int, episodes: int) -> float:
    """drlzoo's protocol on rl-zoo's final model ``<EnvId>.zip``: ``episodes`` deterministic
    episodes on a separate env seeded ``seed + 10_000``, observations normalised with the
    saved VecNormalize statistics, frozen, where the entry normalises."""
    import gymnasium as gym
    from stable_baselines3 import A2C, DDPG, DQN, PPO, SAC, TD3
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    classes: dict[str, Any] = {"a2c": A2C, "ddpg": DDPG, "dqn": DQN, "ppo": PPO, "sac": SAC,
                               "td3": TD3}
    if algo == "trpo":
        from sb3_contrib import TRPO

        classes["trpo"] = TRPO
    env_id = ENV_IDS[env]
    model = classes[algo].load(exp / f"{env_id}.zip", device="cpu")
    stats = exp / env_id / "vecnormalize.pkl"
    obs_fn = None
    if stats.exists():
        norm = VecNormalize.load(str(stats), DummyVecEnv([lambda: gym.make(env_id)]))
        norm.training = False
        obs_fn = norm.normalize_obs
    return evaluate_sb3(model, gym.make(env_id), episodes, seed + 10_000, obs_fn)


def run(algo: str, env: str, seed: int, python: str, eval_every: int, episodes: int,
        runs_root: Path) -> dict:
    """One seed of rl-zoo's command; its record (see the module docstring)."""
    folder = run_dir(runs_root, algo, env, seed)
    if folder.exists():  # a seed cut off earlier: rl-zoo cannot continue it
        shutil.rmtree(folder)
    cmd = [python, "-m", "rl_zoo3.train", "--algo", algo, "--env", ENV_IDS[env],
           "--seed", str(seed), "-f", str(folder), "--eval-freq", str(eval_every),
           "--eval-episodes", str(episodes), "--n-eval-envs", "1", "--num-threads", "1",
           "--verbose", "0"]
    env_vars = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    t = time.perf_counter()
    proc = subprocess.run(cmd, env=env_vars, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"rl_zoo3.train failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    exp = experiment_dir(folder, algo, env)
    config = (exp / ENV_IDS[env] / "config.yml").read_text()
    version = subprocess.run([python, "-c", "import rl_zoo3; print(rl_zoo3.__version__)"],
                             capture_output=True, text=True).stdout.strip()
    return {"algo": algo, "env": env, "seed": seed,
            "command": " ".join(["python", *cmd[1:]]), "python": python,
            "rl_zoo3": version,
            "hyperparams": config,
            "final_eval_return_mean": final_eval(exp, algo, env, seed, episodes),
            "callback_curve": callback_curve(exp),
            "wall_s": round(wall, 1),
            "machine": machine(),
            "commit": git_commit(),
            "finished": time.strftime("%Y-%m-%d %H:%M:%S")}


def load(results: Path = RESULTS) -> dict[tuple[str, str], list[dict]]:
    """The finished seeds, ``(algo, env) -> records`` sorted by seed."""
    out: dict[tuple[str, str], list[dict]] = {}
    for p in sorted((results / NAME).glob("*_seed*.json")):
        rec = json.loads(p.read_text())
        out.setdefault((rec["algo"], rec["env"]), []).append(rec)
    for recs in out.values():
        recs.sort(key=lambda r: r["seed"])
    return out


def medians(results: Path = RESULTS) -> dict[tuple[str, str], tuple[float, list[dict]]]:
    """``(algo, env) -> (median final return over seeds, records)``, for matrix.py."""
    return {k: (statistics.median(r["final_eval_return_mean"] for r in recs), recs)
            for k, recs in load(results).items()}


def write_report(argv: list[str], results: Path = RESULTS) -> Path:
    from benchmarks.matrix import PUBLISHED, ZOO_SOURCE, steps_label

    runs = load(results)
    lines = ["# SB3 rl-zoo's own command on this machine, several seeds", "",
             f"- Command (latest invocation): `python benchmarks/rlzoo_here.py "
             f"{' '.join(argv)}`; each seed's own command and rl-zoo's hyperparameter entry "
             "are in its JSON",
             "- Each run: `python -m rl_zoo3.train --algo <algo> --env <EnvId> --seed <k>`, "
             "rl-zoo's hyperparameter file and budget unchanged, one torch thread",
             "- Final: rl-zoo's final model (what its benchmark.py scores), 10 deterministic "
             "episodes on a separate env with frozen VecNormalize statistics (drlzoo's "
             "protocol); best: the best of rl-zoo's EvalCallback evaluations (10 episodes "
             "each)",
             f"- Published: rl-zoo's benchmark.md row, one trained agent ({ZOO_SOURCE})"]
    if runs:
        first = next(iter(runs.values()))[0]
        lines.append(f"- Machine: {first['machine']}; rl_zoo3 {first['rl_zoo3']}; other jobs "
                     "may have shared the cores, so wall times are loaded figures")
    lines += ["", "| env | algo | seeds | final, median | final per seed | best per seed "
              "| wall per seed | published |", "|---|---|---|---|---|---|---|---|"]
    for (algo, env), recs in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        finals = [r["final_eval_return_mean"] for r in recs]
        per = ", ".join(f"{r['seed']}: {f:.1f}" for r, f in zip(recs, finals, strict=True))
        best = ", ".join(f"{max(v for _, v in r['callback_curve']):.1f}" for r in recs)
        walls = ", ".join(f"{r['wall_s']:.0f} s" for r in recs)
        pub = PUBLISHED.get((algo, env))
        zoo = "—" if pub is None else (f"{pub.mean:.1f} ± {pub.std:.1f} at "
                                       f"{steps_label(pub.n_timesteps)}")
        lines.append(f"| {env} | {algo} | {len(recs)} | {statistics.median(finals):.1f} "
                     f"| {per} | {best} | {walls} | {zoo} |")
    lines += ["", f"Per-seed records: [`benchmarks/results/{NAME}/`]({NAME}/).", ""]
    path = results / f"{NAME}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algos", nargs="+", default=["dqn"], choices=ALGOS)
    p.add_argument("--envs", nargs="+", default=list(ENV_IDS), choices=list(ENV_IDS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--python", default=DEFAULT_PYTHON,
                   help="interpreter with rl_zoo3 installed (default $DRLZOO_RLZOO_PYTHON)")
    p.add_argument("--eval-every", type=int, default=5000)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--runs-root", type=Path, default=ROOT / "runs" / "rlzoo")
    p.add_argument("--report", action="store_true", help="rewrite the report only")
    args = p.parse_args()
    argv = sys.argv[1:]
    out = RESULTS / NAME
    todo = [(algo, env, seed) for seed in args.seeds for env in args.envs for algo in args.algos
            if not (out / f"{algo}_{env}_seed{seed}.json").exists()]
    if not args.report and todo:
        try:
            probe = subprocess.run([args.python, "-c", "import rl_zoo3"], capture_output=True)
            failed = probe.returncode != 0
        except OSError:  # no such interpreter
            failed = True
        if failed:
            p.error(f"--python {args.python} cannot import rl_zoo3; install it there "
                    "(pip install rl_zoo3) or set $DRLZOO_RLZOO_PYTHON")
        # The scoring runs here: fail before any training, not after the first run.
        needed = ["stable_baselines3"] + (["sb3_contrib"] if "trpo" in args.algos else [])
        for module in needed:
            try:
                __import__(module)
            except ImportError:
                p.error(f"scoring needs {module} in this interpreter ({sys.executable}); "
                        "pip install -e '.[bench]'")
        out.mkdir(parents=True, exist_ok=True)
        for algo, env, seed in todo:
            print(f"rl-zoo {algo} {env} seed {seed} ...", flush=True)
            rec = run(algo, env, seed, args.python, args.eval_every, args.episodes,
                      args.runs_root)
            record = out / f"{algo}_{env}_seed{seed}.json"
            tmp = record.with_suffix(".tmp")
            tmp.write_text(json.dumps(rec, indent=1))
            tmp.replace(record)
            print(f"  final {rec['final_eval_return_mean']:.1f} in {rec['wall_s']:.0f} s",
                  flush=True)
            write_report(argv)
    print(write_report(argv))


if __name__ == "__main__":
    main()
