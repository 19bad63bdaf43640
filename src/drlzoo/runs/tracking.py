"""Experiment tracking: mirror a run to Weights & Biases (``log.wandb=true``) and/or MLflow
(``log.mlflow=true``), the ``[tracking]`` extra.

- **W&B** gets the resolved config and every scalar the run writes to its event files (the
  tags of docs/architecture.md, "Contracts"), logged with its env step as ``global_step``,
  the x-axis of every chart; then ``summary.json``'s values as the run summary and the
  exit status (0 completed, else 1; an interrupted run is marked preempting, to be
  resumed). Its files go to ``<run dir>/wandb/``.
- **MLflow** gets the flattened config as params, every scalar as a metric at its env step
  (``eval/return_mean``, ``train/episode_return``, ``loss/...``; sent in batches), the
  numbers of ``summary.json`` as metrics at the last step, its ``status`` as a tag, and
  ``summary.json`` and ``checkpoints/best.pt`` as artifacts. Tracking URI: ``log.mlflow_uri``,
  else ``$MLFLOW_TRACKING_URI``, else MLflow's own default.

Each run is one tracked run. Its ids are kept in ``<run dir>/tracking.json``, so a resumed
run continues the same W&B run (``resume="allow"``) and the same MLflow run (a run that
restarts from scratch gets new ones). Points that a killed process logged after its last
checkpoint are logged again by the resumed one: TensorBoard purges them, the trackers
cannot. In a sweep
(``-m``) every job is its own tracked run: the W&B group defaults to the sweep dir's name,
and each MLflow run carries the tag ``sweep=<sweep dir name>`` (a tag rather than a parent
run, so parallel jobs never need to agree on one).

Neither package is imported unless enabled (``check_installed`` only looks it up). A
tracker that fails during the run is logged and dropped: tracking never fails training.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import logging
import math
import secrets
import string
import time
from pathlib import Path
from typing import Any, Protocol

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode

from drlzoo.config import LogConfig, TrainConfig, env_short_name
from drlzoo.errors import ConfigError, DrlzooError
from drlzoo.runs.checkpoint import best_path
from drlzoo.runs.logger import RunLogger, write_json_atomic
from drlzoo.runs.resume import flatten

log = logging.getLogger("drlzoo")

TRACKING_FILE = "tracking.json"  # in the run dir: the tracked runs' ids, for resume
INSTALL_HINT = "pip install 'drlzoo[tracking]'"
# Numbers of summary.json that become MLflow metrics (the rest are params or tags).
SUMMARY_METRICS = ("steps_done", "final_eval_return_mean", "final_eval_return_std",
                   "best_eval_return_mean", "best_eval_step", "wall_time_s", "sps")
MLFLOW_STATUS = {"completed": "FINISHED", "interrupted": "KILLED", "failed": "FAILED"}


def check_installed(cfg: LogConfig) -> None:
    """Refuse an enabled tracker whose package is missing, before anything is written
    (``ConfigError``: one line, exit status 2). Looks the package up without importing it."""
    for enabled, package in ((cfg.wandb, "wandb"), (cfg.mlflow, "mlflow")):
        if enabled and importlib.util.find_spec(package) is None:
            raise ConfigError(f"log.{package}=true needs the {package} package: {INSTALL_HINT}")


def sweep_dir() -> Path | None:
    """The sweep dir of a multirun job (Hydra's ``hydra.sweep.dir``), else None."""
    if not HydraConfig.initialized():
        return None
    hydra_cfg = HydraConfig.get()
    return Path(hydra_cfg.sweep.dir) if hydra_cfg.mode == RunMode.MULTIRUN else None


def run_name(tc: TrainConfig, run_dir: Path, sweep: Path | None) -> str:
    """The tracked run's display name: the run dir below the sweep dir in a sweep
    (``CartPole/dqn/seed0``), else ``<Env>/<algo>/<run dir name>``."""
    if sweep is not None:
        try:
            return run_dir.resolve().relative_to(sweep.resolve()).as_posix()
        except ValueError:
            pass  # a hydra.sweep.subdir that leads out of the sweep dir
    return f"{env_short_name(tc.env.id)}/{tc.algo.name}/{run_dir.name}"


def param_values(config: dict[str, Any]) -> dict[str, str]:
    """The resolved config as MLflow params: dotted keys, values as on the command line
    (``true``, ``null``, ``[64, 64]``; strings as they are)."""
    return {key: value if isinstance(value, str) else json.dumps(value)
            for key, value in flatten(config).items()}


def _new_id() -> str:
    """A W&B run id: 12 random base-36 characters (W&B's own ids are 8)."""
    return "".join(secrets.choice(string.ascii_lowercase + string.digits) for _ in range(12))


class _Tracker(Protocol):
    """One backend's run."""

    name: str

    def scalars(self, values: dict[str, float], step: int) -> None: ...

    def finish(self, summary: dict[str, Any] | None, status: str, run_dir: Path) -> None: ...


class _WandbRun:
    """A W&B run that gets each scalar as the run logs it, at its env step (``global_step``).

    The scalars are handed over directly rather than through W&B's TensorBoard sync, which
    picks the event files to read from the log dir itself: once (in CI), a resume started
    right after the previous session read that session's file too, and logged its points
    (steps 100 and 200) into the resumed run again. Handed over, each point is logged once."""

    name = "W&B"

    def __init__(self, cfg: LogConfig, config: dict[str, Any], run_dir: Path, name: str,
                 run_id: str, sweep: Path | None) -> None:
        wandb = importlib.import_module("wandb")
        self.run = wandb.init(
            project=cfg.wandb_project, entity=cfg.wandb_entity,
            group=cfg.wandb_group or (sweep.name if sweep is not None else None),
            tags=list(cfg.wandb_tags) or None, name=name, id=run_id, resume="allow",
            dir=str(run_dir), config=config,
            # Every drlzoo run is its own W&B run, also from Python (drlzoo.train(...))
            # while a W&B run of the caller's is active.
            reinit="finish_previous",
        )
        # Charts over env steps, as in TensorBoard, not over W&B's own call counter.
        self.run.define_metric("global_step")
        self.run.define_metric("*", step_metric="global_step")

    def scalars(self, values: dict[str, float], step: int) -> None:
        self.run.log({**{tag: float(v) for tag, v in values.items()}, "global_step": step})

    def finish(self, summary: dict[str, Any] | None, status: str, run_dir: Path) -> None:
        if summary is not None:
            self.run.summary.update({k: v for k, v in summary.items() if v is not None})
        if status == "interrupted":
            self.run.mark_preempting()  # W&B's state of a run stopped to be resumed
        self.run.finish(exit_code=0 if status == "completed" else 1)


class _MlflowRun:
    """An MLflow run: params at the start, metrics in batches, artifacts at the end."""

    name = "MLflow"
    BATCH = 1000  # MLflow's limit of metrics per log_batch call
    FLUSH_S = 10.0  # send pending metrics at least this often

    def __init__(self, cfg: LogConfig, config: dict[str, Any], run_dir: Path, name: str,
                 run_id: str | None, sweep: Path | None) -> None:
        mlflow = importlib.import_module("mlflow")
        self.entities = importlib.import_module("mlflow.entities")
        self.client = mlflow.MlflowClient(tracking_uri=cfg.mlflow_uri)
        self.run_id = self._resumed(run_id) or self._create(cfg, name, run_dir, sweep)
        logged = self.client.get_run(self.run_id).data.params
        # Params cannot change once logged: a resumed run adds only new keys (total_steps
        # keeps the value the run started with; steps_done is a metric).
        params = [self.entities.Param(k, v) for k, v in param_values(config).items()
                  if k not in logged]
        for i in range(0, len(params), 100):  # MLflow's limit of params per call
            self.client.log_batch(self.run_id, params=params[i:i + 100])
        self.pending: list[Any] = []
        self.last_flush = time.monotonic()

    def _resumed(self, run_id: str | None) -> str | None:
        """The stored run, reopened, or None when there is none (or this URI lacks it)."""
        if run_id is None:
            return None
        exceptions = importlib.import_module("mlflow.exceptions")
        try:
            self.client.get_run(run_id)
        except exceptions.MlflowException:
            log.warning("MLflow run %s not found at %s: starting a new one", run_id,
                        self.client.tracking_uri)
            return None
        self.client.update_run(run_id, status="RUNNING")
        return run_id

    def _create(self, cfg: LogConfig, name: str, run_dir: Path, sweep: Path | None) -> str:
        exceptions = importlib.import_module("mlflow.exceptions")
        experiment = self.client.get_experiment_by_name(cfg.mlflow_experiment)
        if experiment is not None:
            experiment_id = experiment.experiment_id
        else:
            try:
                experiment_id = self.client.create_experiment(cfg.mlflow_experiment)
            except exceptions.MlflowException:  # a parallel job of the sweep created it
                experiment = self.client.get_experiment_by_name(cfg.mlflow_experiment)
                if experiment is None:
                    raise
                experiment_id = experiment.experiment_id
        tags = {"run_dir": str(run_dir.resolve())}
        if sweep is not None:
            tags["sweep"] = sweep.name
        return str(self.client.create_run(experiment_id, run_name=name, tags=tags).info.run_id)

    def scalars(self, values: dict[str, float], step: int) -> None:
        now_ms = int(time.time() * 1000)
        self.pending += [self.entities.Metric(tag, float(v), now_ms, step)
                         for tag, v in values.items() if math.isfinite(v)]
        if len(self.pending) >= self.BATCH or time.monotonic() - self.last_flush > self.FLUSH_S:
            self.flush()

    def flush(self) -> None:
        pending, self.pending = self.pending, []
        for i in range(0, len(pending), self.BATCH):
            self.client.log_batch(self.run_id, metrics=pending[i:i + self.BATCH])
        self.last_flush = time.monotonic()

    def finish(self, summary: dict[str, Any] | None, status: str, run_dir: Path) -> None:
        try:
            if summary is not None:
                step = int(summary["steps_done"])
                self.scalars({k: float(summary[k]) for k in SUMMARY_METRICS
                              if summary.get(k) is not None}, step)
            self.flush()
            self.client.set_tag(self.run_id, "status", status)
            if summary is not None and "error" in summary:
                self.client.set_tag(self.run_id, "error", str(summary["error"])[:5000])
            if (run_dir / "summary.json").is_file():
                self.client.log_artifact(self.run_id, str(run_dir / "summary.json"))
            if best_path(run_dir).is_file():
                self.client.log_artifact(self.run_id, str(best_path(run_dir)), "checkpoints")
        finally:
            self.client.set_terminated(self.run_id, MLFLOW_STATUS.get(status, "FAILED"))


class Tracking:
    """The trackers a run's config enables (none, W&B, MLflow or both): ``start`` them
    with the run, hand them each scalar (``scalars``, through ``TrackedLogger``), and
    ``finish`` them once however the run ends."""

    def __init__(self, trackers: list[_Tracker], run_dir: Path) -> None:
        self.trackers, self.run_dir = trackers, run_dir
        self.listening = list(trackers)  # those still taking scalars
        self.finished = False

    @classmethod
    def start(cls, tc: TrainConfig, config: dict[str, Any], run_dir: Path,
              resumed: bool) -> Tracking:
        """Start the enabled trackers of ``tc.log`` for the run in ``run_dir`` (``config``:
        its resolved config). ``resumed``: continue the tracked runs of ``tracking.json``;
        else new ones (a run restarted from scratch gets new tracked runs). A tracker that
        cannot start (no W&B login, an unreachable server) is a ``DrlzooError`` (exit 2)."""
        cfg = tc.log
        trackers: list[_Tracker] = []
        if not (cfg.wandb or cfg.mlflow):
            return cls(trackers, run_dir)
        path = run_dir / TRACKING_FILE
        ids: dict[str, Any] = json.loads(path.read_text()) if resumed and path.is_file() else {}
        sweep = sweep_dir()
        name = run_name(tc, run_dir, sweep)
        key = "log.wandb"
        try:
            if cfg.wandb:
                ids["wandb_id"] = ids.get("wandb_id") or _new_id()
                trackers.append(_WandbRun(cfg, config, run_dir, name, ids["wandb_id"], sweep))
            if cfg.mlflow:
                key = "log.mlflow"
                mlflow_run = _MlflowRun(cfg, config, run_dir, name, ids.get("mlflow_run_id"),
                                        sweep)
                trackers.append(mlflow_run)
                ids["mlflow_run_id"] = mlflow_run.run_id
            write_json_atomic(path, ids)
        except BaseException as e:
            cls(trackers, run_dir).finish(None, "failed")  # the trackers that did start
            if not isinstance(e, Exception):
                raise  # Ctrl-C while starting
            first = (str(e).strip() or type(e).__name__).splitlines()[0]
            raise DrlzooError(f"{key}=true: could not start tracking: {first}") from None
        return cls(trackers, run_dir)

    def scalars(self, values: dict[str, float], step: int) -> None:
        """Hand one TensorBoard event's scalars to the trackers that take them; one that
        fails gets no more (``finish`` still ends its run)."""
        for tracker in list(self.listening):
            try:
                tracker.scalars(values, step)
            except Exception as e:
                log.warning("%s stopped taking this run's scalars: %s", tracker.name, e)
                self.listening.remove(tracker)

    def finish(self, summary: dict[str, Any] | None, status: str) -> None:
        """End each tracked run with the run's ``summary`` (None when the run never got
        one) and ``status`` (completed, interrupted or failed). Once; later calls do
        nothing. Errors are logged, never raised: the run itself has ended."""
        if self.finished:
            return
        self.finished = True
        for tracker in self.trackers:
            try:
                tracker.finish(summary, status, self.run_dir)
            except (Exception, KeyboardInterrupt) as e:  # a Ctrl-C cuts a slow upload short
                log.warning("could not finish the %s run: %s", tracker.name,
                            str(e) or type(e).__name__)


class TrackedLogger(RunLogger):
    """The run logger that also hands every scalar to the run's ``Tracking``."""

    def __init__(self, tracking: Tracking, run_dir: Path, total_steps: int,
                 initial_step: int = 0, progress: bool = True,
                 purge_step: int | None = None) -> None:
        super().__init__(run_dir, total_steps, initial_step=initial_step, progress=progress,
                         purge_step=purge_step)
        self.tracking = tracking

    def scalars(self, values: dict[str, float], step: int) -> None:
        super().scalars(values, step)
        if self.tracking.listening:
            self.tracking.scalars(values, step)
