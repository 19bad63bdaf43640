"""Peer reference for the on-policy MuJoCo benchmarks: SB3's own A2C or PPO with SB3 rl-zoo's
setting, evaluated with drlzoo's protocol.

    python benchmarks/sb3_mujoco.py --algo a2c --env HalfCheetah --seeds 0 1 --steps 1000000
    python benchmarks/sb3_mujoco.py --algo ppo --env Hopper --seeds 0 1 2

The setting is read from drlzoo's own ``configs/tuned/<algo>_<Env>.yaml`` and translated key
by key into SB3's arguments (``sb3_kwargs``), so both sides run the same rl-zoo entry by
construction:

- A2C: rl-zoo's MuJoCo entry (``hyperparams/a2c.yml``) is SB3's A2C defaults -- one env,
  5-step rollouts, RMSprop 7e-4, no entropy bonus, 64-64 tanh nets with orthogonal init --
  inside ``VecNormalize`` (observations and rewards); the tuned file states only the
  normalisation and the zero entropy bonus, and the rest are SB3's defaults on both sides.
- PPO: rl-zoo's per-env entry (``hyperparams/ppo.yml``): rollout length, minibatch, epochs,
  learning rate, clip range, GAE lambda, coefficients, gradient clip, the 256-256 ReLU nets
  with ``log_std_init`` and ``ortho_init``, and ``VecNormalize`` with the entry's gamma.

The peer runs on the same ``<Env>-v5`` and is evaluated the way drlzoo evaluates: the
deterministic policy, observations normalised with the training statistics frozen, 10
episodes on a separate env, every ``--eval-every`` steps and at the end. So "is drlzoo below
the zoo's published number because of drlzoo, or because of the env version, the seed or the
evaluation?" is answered side by side on this machine.

Each seed's result is written to ``benchmarks/results/<name>_sb3/<algo>_seed<k>.json`` as it
finishes and ``<name>_sb3.md`` is rewritten (next to drlzoo's ``<name>.md``); seeds whose
JSON exists are skipped, and a seed cut off between evaluations continues from its last one
(model, VecNormalize statistics and curve saved under ``runs/sb3/``; see ``run``).
SB3 is a dev/benchmark dependency only; drlzoo itself never imports it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import evaluate_sb3, git_commit, machine

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
TUNED = ROOT / "configs" / "tuned"
ALGOS = ("a2c", "ppo")

# drlzoo's algo keys -> SB3's constructor arguments (same meaning, SB3's name).
_SAME_KEYS = {"n_steps": "n_steps", "batch_size": "batch_size", "gamma": "gamma",
              "lr": "learning_rate", "ent_coef": "ent_coef", "vf_coef": "vf_coef",
              "clip_range": "clip_range", "n_epochs": "n_epochs", "gae_lambda": "gae_lambda",
              "max_grad_norm": "max_grad_norm"}
# Keys that need no argument: both sides' defaults agree, or they are read separately below.
_HANDLED = {"num_envs", "normalize_obs", "normalize_reward", "lr_schedule",
            "clip_range_schedule", "hidden_sizes", "activation", "log_std_init", "ortho_init"}


def sb3_kwargs(algo: str, env: str) -> tuple[dict[str, Any], dict[str, Any], int]:
    """SB3's ``(model kwargs, VecNormalize kwargs, n_envs)`` for drlzoo's tuned
    ``<algo>_<env>.yaml``.

    Raises ``ValueError`` for a tuned key this translation does not know, or a schedule other
    than ``constant``, rather than silently running the peer in a different setting."""
    from omegaconf import OmegaConf

    path = TUNED / f"{algo}_{env}.yaml"
    if not path.exists():
        choices = sorted(p.stem.split("_", 1)[1] for p in TUNED.glob(f"{algo}_*.yaml"))
        raise ValueError(f"no tuned {algo} file for env {env!r}; choose one of {choices}")
    tuned = OmegaConf.to_container(OmegaConf.load(path))
    assert isinstance(tuned, dict)
    cfg: dict[str, Any] = tuned.get("algo", {})
    unknown = sorted(set(cfg) - set(_SAME_KEYS) - _HANDLED)
    if unknown:
        raise ValueError(f"{path.name}: keys {unknown} have no SB3 translation here")
    for key in ("lr_schedule", "clip_range_schedule"):
        if cfg.get(key, "constant") != "constant":
            raise ValueError(f"{path.name}: {key}={cfg[key]} is not translated (only constant)")
    kwargs = {sb3: cfg[ours] for ours, sb3 in _SAME_KEYS.items() if ours in cfg}
    policy: dict[str, Any] = {}
    if "hidden_sizes" in cfg:
        policy["net_arch"] = {"pi": list(cfg["hidden_sizes"]), "vf": list(cfg["hidden_sizes"])}
    if "activation" in cfg:
        import torch.nn as nn

        policy["activation_fn"] = {"tanh": nn.Tanh, "relu": nn.ReLU}[cfg["activation"]]
    for key in ("log_std_init", "ortho_init"):
        if key in cfg:
            policy[key] = cfg[key]
    if policy:
        kwargs["policy_kwargs"] = policy
    # rl-zoo's `normalize: true` is VecNormalize with the entry's gamma (SB3's default 0.99
    # when the entry has none, as for A2C).
    norm = {"norm_obs": bool(cfg.get("normalize_obs", False)),
            "norm_reward": bool(cfg.get("normalize_reward", False)),
            "gamma": float(cfg.get("gamma", 0.99))}
    return kwargs, norm, int(cfg.get("num_envs", 1))


def run(algo: str, env: str, seed: int, steps: int, eval_every: int, episodes: int,
        partial: Path) -> dict:
    """One seed of SB3's ``algo`` on ``<env>-v5``, evaluated every ``eval_every`` steps.

    At each evaluation the model, the VecNormalize statistics and the curve so far are saved
    in ``partial`` (each file written whole, then renamed), and a seed that was cut off
    continues from there: SB3 saves no RNG or env state, so a continued seed is a new
    segment (its envs reseeded with ``seed + 1000 * segment``, a fresh episode), not the
    uninterrupted run's exact continuation; the record counts its ``segments``."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    kwargs, norm, n_envs = sb3_kwargs(algo, env)
    env_id, cls = f"{env}-v5", {"a2c": A2C, "ppo": PPO}[algo]
    progress_file = partial / "progress.json"
    progress = json.loads(progress_file.read_text()) if progress_file.exists() else None
    segment = 0 if progress is None else progress["segments"]
    train_env = make_vec_env(env_id, n_envs=n_envs, seed=seed + 1000 * segment)
    if progress is None:
        venv = VecNormalize(train_env, **norm)
        model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **kwargs)
        evals: list[tuple[int, float]] = []
        train_before = 0.0
    else:
        venv = VecNormalize.load(str(partial / "vecnormalize.pkl"), train_env)
        model = cls.load(partial / "model.zip", env=venv, device="cpu")
        model.set_random_seed(seed + 1000 * segment)
        evals = [(int(s), float(v)) for s, v in progress["evals"]]
        train_before = progress["train_s"]
        print(f"  {algo} seed {seed}: continuing at step {model.num_timesteps} "
              f"(segment {segment + 1})", flush=True)
    eval_env = gym.make(env_id)
    eval_env.reset(seed=seed + 10_000 + segment)  # later evaluations continue its RNG
    t = time.perf_counter()

    def evaluate(model: Any) -> float:
        # normalize_obs uses the training statistics without updating them (frozen).
        return evaluate_sb3(model, eval_env, episodes, None, venv.normalize_obs)

    def save(model: Any) -> None:
        partial.mkdir(parents=True, exist_ok=True)
        model.save(partial / "model.tmp.zip")
        (partial / "model.tmp.zip").replace(partial / "model.zip")
        venv.save(str(partial / "vecnormalize.tmp.pkl"))
        (partial / "vecnormalize.tmp.pkl").replace(partial / "vecnormalize.pkl")
        tmp = partial / "progress.tmp.json"  # last: it names only files already complete
        tmp.write_text(json.dumps({"segments": segment + 1, "evals": evals,
                                   "train_s": train_before + time.perf_counter() - t}))
        tmp.replace(progress_file)

    class Every(BaseCallback):
        def _on_step(self) -> bool:
            # num_timesteps advances by n_envs per step: evaluate on crossing a multiple.
            if (self.num_timesteps // eval_every > (self.num_timesteps - n_envs) // eval_every
                    and self.num_timesteps < steps):
                evals.append((self.num_timesteps, evaluate(self.model)))
                print(f"  {algo} seed {seed} step {self.num_timesteps}: {evals[-1][1]:.1f}",
                      flush=True)
                save(self.model)
            return True

    model.learn(total_timesteps=steps - model.num_timesteps, callback=Every(),
                reset_num_timesteps=progress is None)
    train_s = train_before + time.perf_counter() - t  # learn(), evaluations included
    evals.append((steps, evaluate(model)))
    return {"seed": seed, "evals": evals, "final_eval_return_mean": evals[-1][1],
            "best_eval_return_mean": max(v for _, v in evals),
            # wall_s adds the final evaluation to learn()'s time, as before segments existed.
            "wall_s": round(train_before + time.perf_counter() - t, 1),
            "train_s": round(train_s, 1),
            "segments": segment + 1,
            "sb3_kwargs": {k: repr(v) for k, v in {**kwargs, **norm, "n_envs": n_envs}.items()}}


def write_report(name: str, env: str, steps: int, out_dir: Path) -> Path:
    import stable_baselines3

    lines = [f"# SB3 on-policy peers (rl-zoo MuJoCo settings) on {env}-v5, {steps:,} env steps",
             "",
             f"- Command: `python benchmarks/sb3_mujoco.py --algo <algo> --env {env} "
             f"--steps {steps} --seeds <k>`; stable-baselines3 {stable_baselines3.__version__}",
             "- Settings: each algo's `configs/tuned/<algo>_" + env + ".yaml`, translated to "
             "SB3's arguments by `sb3_kwargs` (each run's JSON lists them)",
             "- Score: deterministic policy, frozen VecNormalize statistics, `--episodes` "
             "episodes (10 unless a run's JSON says otherwise) on a separate env (drlzoo's "
             "protocol)"]
    for algo in ALGOS:
        recs = sorted((json.loads(p.read_text()) for p in out_dir.glob(f"{algo}_seed*.json")),
                      key=lambda r: r["seed"])
        if not recs:
            continue
        finals = [r["final_eval_return_mean"] for r in recs]
        lines += ["", f"## SB3 {algo.upper()}", "", f"- Machine: {recs[0]['machine']}", "",
                  "| seed | final eval | best eval | eval curve (step: return) | wall time "
                  "| segments |",
                  "|---|---|---|---|---|---|"]
        for r in recs:
            curve = ", ".join(f"{s // 1000}k: {v:.0f}" for s, v in r["evals"])
            # A seed continued after a stop is a new segment (reseeded, a fresh episode), not
            # the uncut run: the report says so rather than passing it off as one.
            segments = r.get("segments", 1)
            cut = "1 (uncut)" if segments == 1 else f"{segments} (continued {segments - 1}×)"
            lines.append(f"| {r['seed']} | {r['final_eval_return_mean']:.1f} "
                         f"| {r['best_eval_return_mean']:.1f} | {curve} "
                         f"| {r['wall_s'] / 60:.0f} min | {cut} |")
        std = statistics.stdev(finals) if len(finals) > 1 else 0.0
        lines += ["", f"Final eval over {len(finals)} seed(s): "
                  f"**{statistics.mean(finals):.1f} ± {std:.1f}** (± = std over seeds)."]
    path = out_dir.parent / f"{name}_sb3.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algo", choices=ALGOS, default="a2c")
    ap.add_argument("--env", default="HalfCheetah")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--eval-every", type=int, default=50_000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--name", default=None,
                    help="results name (default <env>_<steps/1000>k_onpolicy, 1M: _1m_)")
    ap.add_argument("--results-dir", type=Path, default=RESULTS)
    ap.add_argument("--runs-dir", type=Path, default=ROOT / "runs" / "sb3",
                    help="where a seed in progress keeps its last evaluation's state")
    args = ap.parse_args()
    try:
        sb3_kwargs(args.algo, args.env)  # a bad pair fails here, before any run
    except ValueError as e:
        ap.error(str(e))
    tag = "1m" if args.steps == 1_000_000 else f"{args.steps // 1000}k"
    name = args.name or f"{args.env.lower()}_{tag}_onpolicy"
    out_dir = args.results_dir / f"{name}_sb3"  # not <name>/: returns.py reads its JSONs
    out_dir.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        path = out_dir / f"{args.algo}_seed{seed}.json"
        if path.exists():
            print(f"{args.algo} seed {seed}: done already ({path})")
            continue
        commit = git_commit()
        partial = args.runs_dir / name / f"{args.algo}_seed{seed}"  # git-ignored runs/
        rec = run(args.algo, args.env, seed, args.steps, args.eval_every, args.episodes,
                  partial)
        rec.update(algo=args.algo, env=f"{args.env}-v5", steps=args.steps,
                   episodes=args.episodes, eval_every=args.eval_every, commit=commit,
                   machine=machine(), finished=time.strftime("%Y-%m-%d %H:%M:%S"))
        tmp = path.with_suffix(".json.tmp")  # a cut write leaves no half JSON behind
        tmp.write_text(json.dumps(rec, indent=1) + "\n")
        tmp.replace(path)
        shutil.rmtree(partial, ignore_errors=True)
        report = write_report(name, args.env, args.steps, out_dir)
        print(f"{args.algo} seed {seed}: final {rec['final_eval_return_mean']:.1f} "
              f"({rec['wall_s'] / 60:.1f} min); report {report}", flush=True)
    write_report(name, args.env, args.steps, out_dir)


if __name__ == "__main__":
    main()
