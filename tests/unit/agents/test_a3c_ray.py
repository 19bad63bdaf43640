"""A3C's Ray backend (issue 15, part 3; Mnih et al. 2016, Algorithm S3 with the learner as
an asynchronous parameter server, ``loops/ray_workers.py``) on a local Ray cluster: the
learner applies the gradients of both actors, an actor that raises fails the run in one
line, and a missing ``[ray]`` extra is refused before the run starts. (An address where no
cluster answers: ``tests/robust/test_a3c_faults.py``, through the CLI.)

Ray takes seconds to start on this machine's two shared cores, so one local cluster serves
the module's tests: the loop uses a Ray already initialised in its process as it is, and
leaves it up (``ray_workers.ray_cluster``).
"""

from __future__ import annotations

import json
import logging
import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import torch

import drlzoo
from drlzoo.errors import ConfigError, RunFailedError
from tests.conftest import train_config
from tests.unit.agents.test_a3c import run_loop

RAY_A3C = ["algo=a3c", "env=CartPole", "algo.backend=ray", "algo.workers=2",
           "algo.hidden_sizes=[16]", "eval.episodes=1", "log.progress=false"]
READY = re.compile(r"a3c: 2 workers \(pids (\d+), (\d+)\)")


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False,
             logging_level=logging.WARNING)
    yield ray
    ray.shutdown()


def gone(pid: int, timeout: float = 15.0) -> bool:
    """Has process ``pid`` exited (``ray.kill`` is asynchronous: give it a moment)?"""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except FileNotFoundError:
            return True
        if stat.rsplit(")", 1)[1].split()[0] in ("Z", "X"):
            return True
        time.sleep(0.1)
    return False


def test_ray_backend_on_a_local_cluster_the_learner_applies_gradients_from_both_actors(
    cluster: Any, tmp_path: Path,
) -> None:
    tc = train_config(*RAY_A3C, "total_steps=400", "eval.every=200", "log.every=100")
    loop, theta0 = run_loop(tc, tmp_path)
    s, agent = loop.state, loop.agent
    applied = loop.workers.applied  # type: ignore[attr-defined]
    assert applied[0] > 0 and applied[1] > 0, applied
    assert sum(applied) == s.updates
    # One learner applies every gradient, one at a time: no update is lost to a race.
    assert agent.optimizer.steps == s.updates
    assert not torch.equal(agent.optimizer.flat, theta0)
    assert 400 <= s.step < 400 + 2 * 5
    assert loop.worker_threads == [1, 1]
    assert s.eval_rounds == 2 and s.episodes > 0  # at 200, and the final one at 400
    assert all(gone(pid) for pid in loop.worker_pids)  # the actors were killed


def test_an_actor_that_raises_fails_the_run_with_its_error_in_one_line(
    cluster: Any, tmp_path: Path, caplog: pytest.LogCaptureFixture,
) -> None:
    """``tests/robust/faulty_env.py`` raises in worker 1's env, as in the process backend's
    test: the actor is named like a worker process."""
    run_dir = tmp_path / "run"
    with caplog.at_level(logging.INFO, logger="drlzoo"), pytest.raises(RunFailedError) as e:
        drlzoo.train([*RAY_A3C, "env.id=FaultyCartPole-v0",
                      "env.imports=[tests.robust.faulty_env]", "total_steps=100000",
                      "eval.every=0", f"hydra.run.dir={run_dir}"])
    assert str(e.value) == "a3c worker 1 failed: RuntimeError: injected fault after 300 steps"
    assert "faulty_env.py" in caplog.text  # the actor's traceback is in the log
    m = READY.search(caplog.text)
    assert m is not None, caplog.text
    assert all(gone(int(pid)) for pid in m.groups())  # the other actor too
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and "injected fault" in summary["error"]


def test_backend_ray_without_ray_installed_is_refused_naming_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray: ImportError
    run_dir = tmp_path / "run"
    with pytest.raises(ConfigError) as e:
        drlzoo.train([*RAY_A3C, f"hydra.run.dir={run_dir}"])
    assert str(e.value) == ('algo.backend=ray needs Ray, which is not installed: '
                            'pip install -e ".[ray]"')
    assert e.value.exit_code == 2
    assert not run_dir.exists(), "a refused run leaves no run dir behind"
