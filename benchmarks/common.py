"""Helpers shared by the benchmark scripts: machine description, TensorBoard scalars."""

from __future__ import annotations

import fcntl
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf


def machine() -> str:
    """One line naming the CPU, cores, memory and library versions."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB RAM"
    except (OSError, ValueError, IndexError):
        pass
    import torch

    return (
        f"{cpu}, {os.cpu_count()} cores{mem}; Python {platform.python_version()}, "
        f"torch {torch.__version__} ({torch.backends.cpu.get_cpu_capability()})"
    )


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True, cwd=Path(__file__).resolve().parent)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def source_commit() -> str:
    """The commit the library code of this checkout is at, ``+dirty`` when ``src/`` has
    uncommitted changes: what a measurement that runs ``drlzoo`` from this tree ran."""
    commit = git_commit()
    try:
        out = subprocess.run(["git", "status", "--porcelain", "--", "src"],
                             capture_output=True, text=True, check=True,
                             cwd=Path(__file__).resolve().parent.parent)
    except (OSError, subprocess.CalledProcessError):
        return commit
    return commit + ("+dirty" if out.stdout.strip() else "")


def replay_agent(spec: list[str], fill_steps: int) -> tuple[Any, Any, Any, Any, float]:
    """The env, agent and replay of ``python -m drlzoo.train <spec> threads=1``, built as the
    trainer builds them (one torch thread, seed 0), the replay filled with ``fill_steps``
    random-policy steps (a recurrent agent's acting state noted with each, as the loop
    does). Returns ``(train config, env, agent, storage, ms per env step)``, the last one
    timing ``env.step`` plus ``storage.add``. Imports happen here, so a process whose
    ``PYTHONPATH`` points at another checkout builds that checkout's agent."""
    import numpy as np
    import torch
    from tests.conftest import train_config

    from drlzoo.protocols import RecurrentActor
    from drlzoo.runs.lifecycle import build

    torch.set_num_threads(1)
    torch.manual_seed(0)
    tc = train_config(*spec, "threads=1")
    env, _eval_env, agent, storage = build(tc, torch.device("cpu"))
    if not hasattr(storage, "sample"):
        raise SystemExit(f"{' '.join(spec)}: not a replay agent (its storage has no sample)")
    recurrent = isinstance(agent, RecurrentActor)
    obs, _ = env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(fill_steps):
        if recurrent:
            storage.note_state(agent.acting_state())
        action = env.action_space.sample()
        nxt, r, term, trunc, _ = env.step(action)
        storage.add(obs, np.asarray(action), float(r), nxt, bool(term), bool(trunc))
        obs = nxt if not (term or trunc) else env.reset()[0]
    return tc, env, agent, storage, (time.perf_counter() - t) / fill_steps * 1e3


def time_updates(agent: Any, batch: Any, updates: int, warmup: int = 30) -> float:
    """ms per ``agent.update(batch)`` over ``updates`` calls, after ``warmup`` untimed ones
    (allocator and oneDNN primitives settle in the first few)."""
    for _ in range(warmup):
        agent.update(batch)
    t = time.perf_counter()
    for _ in range(updates):
        agent.update(batch)
    return (time.perf_counter() - t) / updates * 1e3


def scalar_series(run_dir: Path, tag: str) -> list[tuple[int, float]]:
    """A TensorBoard scalar series of a run, read with TensorBoard's own reader over all its
    event files (a resumed run's segments too; a resume purges the points it repeats), one
    point per step; empty when the run dir or the tag does not exist."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    if not run_dir.is_dir():
        return []
    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    acc.Reload()
    if tag not in acc.Tags()["scalars"]:
        return []
    return sorted({int(e.step): float(e.value) for e in acc.Scalars(tag)}.items())


def eval_curve(run_dir: Path) -> list[tuple[int, float]]:
    """The ``eval/return_mean`` series of a run."""
    return scalar_series(run_dir, "eval/return_mean")


def evaluate_sb3(model: Any, env: Any, episodes: int, first_seed: int | None,
                 obs_fn: Callable[[Any], Any] | None = None) -> float:
    """drlzoo's evaluation protocol for a stable-baselines3 model: the mean return of
    ``episodes`` deterministic episodes on a separate Gymnasium ``env``, the first reset
    seeded with ``first_seed`` (None: continue the env's RNG). ``obs_fn`` maps raw
    observations to what the model takes (e.g. ``VecNormalize.normalize_obs``)."""
    import numpy as np

    returns = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=first_seed if ep == 0 else None)
        done, total = False, 0.0
        while not done:
            action, _ = model.predict(obs if obs_fn is None else obs_fn(obs),
                                      deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            total += float(r)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def was_cut_with_buffer(run_dir: Path) -> bool:
    """Did a run in ``run_dir`` stop early (``interrupted``, or killed before it wrote a
    summary) after writing a checkpoint that holds its replay buffer?"""
    config, summary = run_dir / ".hydra" / "config.yaml", run_dir / "summary.json"
    if not (run_dir / "checkpoints" / "last.pt").is_file() or not config.is_file():
        return False
    if summary.is_file() and json.loads(summary.read_text())["status"] != "interrupted":
        return False
    return bool(OmegaConf.load(config).checkpoint.buffer)


def train_and_record(overrides: list[str], run_dir: Path, record: Path, workers: int,
                     continue_cut: bool = True) -> dict:
    """Runs ``python -m drlzoo.train <overrides>`` into ``run_dir`` (one thread and no
    progress bar unless overridden) and writes its summary, eval curve, command, commit,
    wall time and machine to ``record`` (JSON), which is also returned.

    A ``run_dir`` left by a run that was cut off (a stop signal at the end of a session)
    is continued with ``resume=`` when its checkpoint holds the replay buffer
    (``checkpoint.buffer=true``, the trainer's default; ``was_cut_with_buffer``). The resumed
    run repeats the run that wrote the checkpoint exactly, but the stop's checkpoint is an
    episode boundary (docs/architecture.md, principle 7) that the same command run without
    a stop does not have: from the cut on, its curve is another trajectory of the same
    algorithm. So the record says ``resumed`` and the steps it was resumed at
    (``resumed_at``, from the run's log). Any other leftover is removed and the run starts
    from scratch, as always with ``continue_cut=False`` (a timing that a resume would
    split). ``wall_s`` is then the training time over every segment (``summary.json``'s
    ``wall_time_s``).

    A run dir held by another process raises ``RunningElsewhere``; a record written since
    the caller listed its jobs is returned as it is, without training."""
    # One process per run dir: two invocations of a benchmark (one per core) share its job
    # list, and each skips the runs the other holds or has finished. The lock is released
    # when its process ends, however it ends.
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    lock = (run_dir.parent / f".{run_dir.name}.lock").open("w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise RunningElsewhere(f"{run_dir}: another process is running it") from None
    try:
        if record.exists():  # finished by another invocation since this one listed its jobs
            result: dict = json.loads(record.read_text())
            return result
        return _train_and_record(overrides, run_dir, record, workers, continue_cut)
    finally:
        lock.close()


def resume_steps(run_dir: Path) -> list[int]:
    """The steps a run in ``run_dir`` was resumed at, in order, from its ``train.log``'s
    "resuming ... from step N" lines; [] for a run that was never cut."""
    log = run_dir / "train.log"
    if not log.is_file():
        return []
    return [int(m) for m in re.findall(r"resuming .* from step (\d+)", log.read_text())]


# What a resumed run is, for the reports' keys and the README's footnote.
RESUMED_MEANING = ("the stop's checkpoint is an episode boundary that the same command run "
                   "without a stop does not have, so from there on the run is another "
                   "trajectory of the same algorithm (docs/architecture.md, principle 7)")
# The reports' key line for the "(resumed at N)" mark of ``resumed_note``.
RESUMED_KEY = ("- *resumed at N*: the run was continued after a stop signal from the checkpoint "
               f"written at step N: {RESUMED_MEANING}")


def resumed_note(rec: dict) -> str:
    """`` (resumed at 21,249)`` for a run continued after a stop signal, else ``""``."""
    steps = rec.get("resumed_at") or []
    if not steps and not rec.get("resumed"):
        return ""
    return f" (resumed at {', '.join(f'{s:,}' for s in steps) or 'a cut'})"


class RunningElsewhere(RuntimeError):
    """``train_and_record``: another process holds this run dir's lock."""


def _train_and_record(overrides: list[str], run_dir: Path, record: Path, workers: int,
                      continue_cut: bool) -> dict:
    resumable = continue_cut and "checkpoint.buffer=false" not in overrides and \
        was_cut_with_buffer(run_dir)
    if run_dir.exists() and not resumable:
        shutil.rmtree(run_dir)
    # The caller's overrides come last, so they win over these defaults.
    cmd = [sys.executable, "-m", "drlzoo.train", "threads=1", "log.progress=false",
           f"hydra.run.dir={run_dir}", *overrides]
    if resumable:
        cmd.append(f"resume={run_dir}")
    t, commit = time.time(), git_commit()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    summary = json.loads((run_dir / "summary.json").read_text())
    result = {
        "command": " ".join(cmd[1:]), "commit": commit, "summary": summary,
        "eval_curve": eval_curve(run_dir), "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
        "wall_s": summary["wall_time_s"] if resumable else round(time.time() - t, 1),
        "resumed": resumable, "resumed_at": resume_steps(run_dir), "machine": machine(),
        "parallel_runs": workers,
    }
    record.write_text(json.dumps(result, indent=1) + "\n")
    return result


def run_all(jobs: list[tuple[str, Callable[[], dict]]], workers: int,
            report: Callable[[], Path]) -> None:
    """Runs ``jobs`` (a label and a call returning ``train_and_record``'s record each) on
    ``workers`` threads; as each finishes, prints its final evaluation, wall time and rate,
    and rewrites the benchmark's report with ``report()``. With nothing left to run it
    rewrites the report once, so a finished benchmark's report follows the current code."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    if not jobs:
        print(f"report: {report()}", flush=True)
        return
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(call): label for label, call in jobs}
        for fut in as_completed(futures):
            try:
                sm = fut.result()["summary"]
            except RunningElsewhere as e:
                print(f"{futures[fut]}: skipped, {e}", flush=True)
                continue
            print(f"{futures[fut]}: final eval {sm['final_eval_return_mean']:.1f} "
                  f"({sm['wall_time_s'] / 60:.1f} min, {sm['sps']:.1f} steps/s)", flush=True)
            print(f"report: {report()}", flush=True)


def provenance_lines(script: str, argv: list[str], runs: dict[str, list[dict]]) -> list[str]:
    """The report lines every multi-run benchmark starts with: the latest command, the
    machines and the commits of its runs (``load_records``' records), and the load caveat."""
    records = [r for recs in runs.values() for r in recs]
    machines = sorted({f"{r['machine']}, {r['parallel_runs']} run(s) of this benchmark at a time"
                       for r in records})
    commits = ", ".join(sorted({r["commit"] for r in records}))
    return [
        f"- Command (latest invocation): `python benchmarks/{script} {' '.join(argv)}`; each "
        "run's own command is in its JSON",
        *[f"- Machine: {m}" for m in machines],
        "- Other jobs may have shared the cores (benchmarks/README.md says which); wall times "
        "are loaded figures",
        f"- drlzoo commits of the runs: {commits or '—'}; one torch thread per run",
    ]


def load_records(out_dir: Path) -> dict[str, list[dict]]:
    """The ``<learner>_seed<k>.json`` records in ``out_dir``, per learner, sorted by seed."""
    runs: dict[str, list[dict]] = {}
    for p in sorted(out_dir.glob("*_seed*.json")):
        runs.setdefault(p.name.rsplit("_seed", 1)[0], []).append(json.loads(p.read_text()))
    for recs in runs.values():
        recs.sort(key=lambda r: r["summary"]["seed"])
    return runs


def steps_to(curve: list[tuple[int, float]], target: float) -> int | None:
    """The first evaluation step whose mean return reaches ``target`` (None: never)."""
    return next((s for s, v in curve if v >= target), None)


def learner_row(learner: str, recs: list[dict], target: float) -> str:
    """One report row for a learner's seeds (``load_records``' records): how many seeds,
    the final evaluation mean ± std and per seed, how many seeds reached ``target`` and at
    which step each first did, and the wall time per seed."""
    if not recs:
        return f"| {learner} | 0 | — | — | — | — |"
    import statistics

    finals = [r["summary"]["final_eval_return_mean"] for r in recs]
    spread = statistics.stdev(finals) if len(finals) > 1 else 0.0
    per_seed = ", ".join(f"{r['summary']['seed']}: {f:.0f}"
                         for r, f in zip(recs, finals, strict=True))
    reached = [steps_to(r["eval_curve"], target) for r in recs]
    reach = ", ".join(f"{r['summary']['seed']}: {s if s is not None else 'never'}"
                      for r, s in zip(recs, reached, strict=True))
    walls = ", ".join(f"{r['summary']['wall_time_s'] / 60:.0f} min" for r in recs)
    n_reached = sum(s is not None for s in reached)
    return (f"| {learner} | {len(recs)} | {statistics.mean(finals):.1f} ± {spread:.1f} "
            f"| {per_seed} | {n_reached}/{len(recs)} ({reach}) | {walls} |")


LEARNER_HEADER = ("| learner | seeds | final eval, mean ± std | per seed | seeds that reached "
                  "{target:g} (first step, per seed) | wall time per seed |\n"
                  "|---|---|---|---|---|---|")


def plot_median_curves(runs: dict[str, list[dict]], learners: list[str], title: str,
                       path: Path, hline: float | None = None) -> Path:
    """Eval return against env steps, one colour per learner: each seed thin, the median
    over seeds thick (over the steps every seed has reached)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for i, learner in enumerate(learners):
        color = f"C{i}"
        curves = [r["eval_curve"] for r in runs.get(learner, []) if r["eval_curve"]]
        for c in curves:
            ax.plot([s for s, _ in c], [v for _, v in c], color=color, alpha=0.25, lw=0.8)
        if curves:
            n = min(len(c) for c in curves)
            steps = [s for s, _ in curves[0][:n]]
            med = np.median([[v for _, v in c[:n]] for c in curves], axis=0)
            ax.plot(steps, med, color=color, lw=2, label=f"{learner} (median of {len(curves)})")
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return (10 episodes)")
    ax.set_title(title)
    if hline is not None:
        ax.axhline(hline, color="grey", lw=0.5, ls=":")
    ax.legend(loc="lower right" if hline is not None and hline < 0 else "upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
