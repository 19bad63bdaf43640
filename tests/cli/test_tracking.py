"""Experiment tracking (issue 16 item 4): ``log.wandb=true`` and ``log.mlflow=true``, offline.

W&B runs with ``WANDB_MODE=offline``; what it recorded is read back from the offline run's
``run-<id>.wandb`` file, a LevelDB-style log of W&B's own protobuf records (the config, each
synced scalar, the summary, the exit code). MLflow logs to a local file store under
tmp_path, read back with its client API. The runs are tiny dqn CartPole runs through
``drlzoo.train`` (in this process: no interpreter start per run); the sweep runs through the
command line. The packages are the ``[tracking]`` extra.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import drlzoo
from drlzoo.errors import ConfigError, RunFailedError
from drlzoo.runs import lifecycle, tracking
from drlzoo.runs.tracking import TRACKING_FILE, TrackedLogger, param_values

TINY = ["algo=dqn", "env=CartPole", "algo.learning_starts=100", "algo.train_freq=4",
        "algo.gradient_steps=1", "algo.batch_size=16", "algo.buffer_size=1000",
        "algo.hidden_sizes=[16]", "eval.every=100", "eval.episodes=1",
        "eval.max_episode_steps=50", "log.every=100", "log.progress=false",
        "checkpoint.every=0"]


@pytest.fixture
def offline_wandb(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """W&B without a network or an account, and nothing written outside tmp_path."""
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    for var in ("WANDB_CONFIG_DIR", "WANDB_CACHE_DIR", "WANDB_DATA_DIR"):
        monkeypatch.setenv(var, str(tmp_path / "wandb-home"))


@pytest.fixture
def mlflow_uri(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> str:
    """A local file store (MLflow 3 asks for this opt-in to use one)."""
    pytest.importorskip("mlflow")
    monkeypatch.setenv("MLFLOW_ALLOW_FILE_STORE", "true")
    return f"file:{tmp_path / 'mlruns'}"


def train(run_dir: Path, *overrides: str) -> dict[str, Any]:
    return drlzoo.train([*TINY, *overrides, f"hydra.run.dir={run_dir}"])


def wandb_records(path: Path) -> list[Any]:
    """The records of an offline ``.wandb`` file: a 7-byte header (``:W&B``, magic,
    version), then 32 KiB blocks of chunks, each with a 7-byte header (checksum, length,
    type: 1 full, 2 first, 3 middle, 4 last) and a piece of one serialized ``Record``."""
    from wandb.proto import wandb_internal_pb2

    data = path.read_bytes()
    assert data[:4] == b":W&B"
    records, pos, pending = [], 7, b""
    while pos + 7 <= len(data):
        if 32768 - pos % 32768 < 7:  # a block's tail too short for a header is padding
            pos += 32768 - pos % 32768
            continue
        _checksum, length, kind = struct.unpack("<IHB", data[pos:pos + 7])
        if pos + 7 + length > len(data):
            break  # a chunk still being written
        pending += data[pos + 7:pos + 7 + length]
        pos += 7 + length
        if kind in (1, 4):
            record = wandb_internal_pb2.Record()
            record.ParseFromString(pending)
            records.append(record)
            pending = b""
    return records


def offline_runs(run_dir: Path, count: int = 1) -> list[list[Any]]:
    """The records of the ``count`` offline W&B runs in the run dir, oldest first. W&B's
    service writes a run's last records just after ``finish()`` returns: this waits until
    each file holds its exit record."""
    deadline = time.monotonic() + 30
    while True:
        files = sorted((run_dir / "wandb").glob("offline-run-*/run-*.wandb"))
        runs = [wandb_records(f) for f in files]
        if len(runs) == count and all(of_type(r, "exit") for r in runs):
            return runs
        assert time.monotonic() < deadline, f"{len(runs)} offline runs, not {count} ended ones"
        time.sleep(0.1)


def of_type(records: list[Any], kind: str) -> list[Any]:
    return [getattr(r, kind) for r in records if r.WhichOneof("record_type") == kind]


def synced(records: list[Any], tag: str) -> list[tuple[int, float]]:
    """(env step, value) of each synced point of a TensorBoard tag."""
    points = []
    for history in of_type(records, "history"):
        items = {i.key or "/".join(i.nested_key): json.loads(i.value_json) for i in history.item}
        if tag in items:
            points.append((int(items["global_step"]), float(items[tag])))
    return points


def final_summary(records: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for summary in of_type(records, "summary"):
        out.update({i.key: json.loads(i.value_json) for i in summary.update})
    return out


def tensorboard(run_dir: Path, tag: str) -> list[tuple[int, float]]:
    acc = EventAccumulator(str(run_dir))
    acc.Reload()
    return [(e.step, e.value) for e in acc.Scalars(tag)]


def test_wandb_mirrors_config_and_scalars_and_a_resume_continues_its_run(
        offline_wandb: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mlflow", None)  # W&B alone never imports MLflow
    run_dir = tmp_path / "run"
    summary = train(run_dir, "total_steps=200", "log.wandb=true", "log.wandb_tags=[tiny]")
    ids = json.loads((run_dir / TRACKING_FILE).read_text())
    [records] = offline_runs(run_dir)
    [run] = of_type(records, "run")
    assert (run.run_id, run.display_name, run.project) == (ids["wandb_id"], "CartPole/dqn/run",
                                                           "drlzoo")
    assert list(run.tags) == ["tiny"] and run.run_group == ""  # no group outside a sweep
    config = {i.key: json.loads(i.value_json) for i in run.config.update if i.key != "_wandb"}
    saved = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)["config"]
    assert config == saved  # the resolved config, nested as it is

    # Every TensorBoard point of a tag, at its env step (TensorBoard stores float32).
    points = synced(records, "eval/return_mean")
    assert [s for s, _ in points] == [100, 200]
    assert points == [(s, pytest.approx(v, rel=1e-6))
                      for s, v in tensorboard(run_dir, "eval/return_mean")]
    assert len(synced(records, "train/episode_return")) == len(
        tensorboard(run_dir, "train/episode_return"))
    end = final_summary(records)
    assert end["status"] == "completed" and end["steps_done"] == 200
    assert end["final_eval_return_mean"] == pytest.approx(summary["final_eval_return_mean"])
    assert [e.exit_code for e in of_type(records, "exit")] == [0]

    # The same command with more steps resumes the run: the same W&B run, only new points.
    train(run_dir, "total_steps=300", "log.wandb=true", "log.wandb_tags=[tiny]")
    _, second = offline_runs(run_dir, count=2)
    assert of_type(second, "run")[0].run_id == ids["wandb_id"]
    assert json.loads((run_dir / TRACKING_FILE).read_text()) == ids
    assert [s for s, _ in synced(second, "eval/return_mean")] == [300]
    assert final_summary(second)["steps_done"] == 300


def test_mlflow_logs_params_metrics_and_the_best_model(
        mlflow_uri: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from mlflow import MlflowClient

    monkeypatch.setitem(sys.modules, "wandb", None)  # MLflow alone never imports W&B
    run_dir = tmp_path / "run"
    track = ["log.mlflow=true", f"log.mlflow_uri={mlflow_uri}", "log.mlflow_experiment=tiny"]
    summary = train(run_dir, "total_steps=200", *track)
    client = MlflowClient(mlflow_uri)
    experiment = client.get_experiment_by_name("tiny")
    assert experiment is not None
    [found] = client.search_runs([experiment.experiment_id])
    run_id = json.loads((run_dir / TRACKING_FILE).read_text())["mlflow_run_id"]
    assert found.info.run_id == run_id and found.info.run_name == "CartPole/dqn/run"
    assert found.info.status == "FINISHED" and found.data.tags["status"] == "completed"
    assert "sweep" not in found.data.tags
    saved = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)["config"]
    assert found.data.params == param_values(saved)
    assert found.data.params["algo.hidden_sizes"] == "[16]"

    history = [(m.step, m.value) for m in client.get_metric_history(run_id, "eval/return_mean")]
    assert history == [(s, pytest.approx(v, rel=1e-6))
                       for s, v in tensorboard(run_dir, "eval/return_mean")]
    for key in ("final_eval_return_mean", "best_eval_return_mean", "steps_done"):
        assert found.data.metrics[key] == pytest.approx(summary[key])
    best = Path(client.download_artifacts(run_id, "checkpoints/best.pt", str(tmp_path)))
    assert best.read_bytes() == (run_dir / "checkpoints" / "best.pt").read_bytes()
    assert json.loads(Path(client.download_artifacts(run_id, "summary.json", str(tmp_path / "s"))
                           ).read_text()) == summary

    # A resumed run continues the same MLflow run; params keep the values it started with.
    train(run_dir, "total_steps=300", *track)
    [again] = client.search_runs([experiment.experiment_id])
    assert again.info.run_id == run_id and again.info.status == "FINISHED"
    assert [m.step for m in client.get_metric_history(run_id, "eval/return_mean")] == [
        100, 200, 300]
    assert again.data.metrics["steps_done"] == 300 and again.data.params["total_steps"] == "200"


def test_a_tracker_that_fails_mid_run_never_fails_the_run(
        mlflow_uri: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        caplog: pytest.LogCaptureFixture) -> None:
    from mlflow import MlflowClient

    def unreachable(self: Any) -> None:
        raise ConnectionError("tracking server unreachable")
    monkeypatch.setattr(tracking._MlflowRun, "FLUSH_S", 0.0)  # send at every scalar
    monkeypatch.setattr(tracking._MlflowRun, "flush", unreachable)
    run_dir = tmp_path / "run"
    with caplog.at_level(logging.WARNING, logger="drlzoo"):
        summary = train(run_dir, "total_steps=200", "log.mlflow=true",
                        f"log.mlflow_uri={mlflow_uri}")
    assert summary["status"] == "completed"
    assert caplog.text.count("MLflow stopped taking this run's scalars: tracking server "
                             "unreachable") == 1
    assert "could not finish the MLflow run" in caplog.text
    run_id = json.loads((run_dir / TRACKING_FILE).read_text())["mlflow_run_id"]
    assert MlflowClient(mlflow_uri).get_run(run_id).info.status == "FINISHED"  # ended anyway


@pytest.mark.parametrize("end", ["interrupted", "failed"])
def test_an_interrupted_or_failed_run_ends_its_tracked_runs(
        end: str, offline_wandb: None, mlflow_uri: str, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A stop signal (as Ctrl-C) or a failure mid-run: both tracked runs end, with the
    run's status, and the command ends as without tracking."""
    from mlflow import MlflowClient

    scalars, sent = TrackedLogger.scalars, []

    def stop_at_150(self: TrackedLogger, values: dict[str, float], step: int) -> None:
        scalars(self, values, step)
        if step >= 150 and end == "interrupted" and not sent:
            sent.append(step)
            os.kill(os.getpid(), signal.SIGINT)  # the run's handler stops it at this step
    monkeypatch.setattr(TrackedLogger, "scalars", stop_at_150)

    def disk_full(*args: Any) -> None:
        raise RunFailedError("no space left on device")
    if end == "failed":
        monkeypatch.setattr(lifecycle, "save_checkpoint", disk_full)  # best.pt at step 100

    run_dir = tmp_path / "run"
    expected = SystemExit if end == "interrupted" else RunFailedError
    with pytest.raises(expected) as raised:
        train(run_dir, "total_steps=5000", "log.wandb=true", "log.mlflow=true",
              f"log.mlflow_uri={mlflow_uri}")
    if end == "interrupted":
        assert raised.value.code == 128 + signal.SIGINT
    assert json.loads((run_dir / "summary.json").read_text())["status"] == end

    [records] = offline_runs(run_dir)
    assert final_summary(records)["status"] == end
    assert [e.exit_code for e in of_type(records, "exit")] == [1]
    assert bool(of_type(records, "preempting")) == (end == "interrupted")  # to be resumed
    client = MlflowClient(mlflow_uri)
    run = client.get_run(json.loads((run_dir / TRACKING_FILE).read_text())["mlflow_run_id"])
    assert run.info.status == {"interrupted": "KILLED", "failed": "FAILED"}[end]
    assert run.data.tags["status"] == end


@pytest.mark.parametrize("package", ["wandb", "mlflow"])
def test_a_tracker_without_its_package_is_one_clear_error(
        package: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, package, None)  # as if not installed
    run_dir = tmp_path / "run"
    message = f"log.{package}=true needs the {package} package: pip install 'drlzoo[tracking]'"
    with pytest.raises(ConfigError) as raised:
        train(run_dir, f"log.{package}=true")
    assert str(raised.value) == message and raised.value.exit_code == 2
    assert not run_dir.exists(), "a refused run leaves no run dir behind"


def test_a_sweep_tracks_each_job_grouped_by_the_sweep(
        offline_wandb: None, mlflow_uri: str, tmp_path: Path) -> None:
    """Two jobs, both trackers: one W&B run and one MLflow run per job, the W&B group and
    the MLflow tag ``sweep`` named after the sweep dir. Hydra's basic launcher runs both
    jobs in one process, the harder case for W&B's process-wide state (a parallel launcher
    such as joblib gives each job a process of its own; the tracking code is the same)."""
    from mlflow import MlflowClient

    # The tracking URI from the environment (log.mlflow_uri: null), as on a cluster.
    sweep = tmp_path / "sweep"
    env = {**os.environ, "MLFLOW_TRACKING_URI": mlflow_uri}
    proc = subprocess.run(
        [sys.executable, "-m", "drlzoo.train", "-m", *TINY, "total_steps=150", "seed=0,1",
         "log.wandb=true",
         "log.mlflow=true", f"hydra.sweep.dir={sweep}"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    run_dirs = sorted(p.parent for p in sweep.rglob("summary.json"))
    assert len(run_dirs) == 2
    runs = [of_type(offline_runs(d)[0], "run")[0] for d in run_dirs]
    assert {r.run_group for r in runs} == {"sweep"}
    assert [r.display_name for r in runs] == [d.relative_to(sweep).as_posix() for d in run_dirs]
    assert len({r.run_id for r in runs}) == 2

    client = MlflowClient(mlflow_uri)
    experiment = client.get_experiment_by_name("drlzoo")
    assert experiment is not None
    tracked = client.search_runs([experiment.experiment_id], "tags.sweep = 'sweep'")
    assert sorted(r.data.tags["run_dir"] for r in tracked) == [str(d.resolve()) for d in run_dirs]
    assert {r.info.status for r in tracked} == {"FINISHED"}
