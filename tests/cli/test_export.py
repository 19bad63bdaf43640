"""``python -m drlzoo.export``: the exported ONNX and TorchScript files answer as
``drlzoo.load(run).predict(obs, deterministic=True)`` on real observations of the run's env
(one tiny run per family, shared by the module), the bad inputs are one ``drlzoo: error:``
line with exit status 2, and an existing file is never overwritten unless asked."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import drlzoo
from drlzoo.errors import DrlzooError
from drlzoo.export import export, exportable_algos, main
from tests.unit.test_policy_api import OFF, ON

# algo -> env and overrides: one per family, small nets and few steps. Between them:
# a greedy Q argmax (Discrete), SAC's squashed mean and a Gaussian mean (Pendulum's [-2, 2]
# is rescaled), observation normalisation in the graph (a2c), a categorical mode (trpo).
CASES: dict[str, tuple[str, list[str]]] = {
    "dqn": ("CartPole", OFF),
    "sac": ("Pendulum", OFF),
    "a2c": ("Pendulum", [*ON, "algo.normalize_obs=true", "algo.num_envs=2"]),
    "trpo": ("CartPole", [*ON, "algo.n_steps=100", "algo.vf_batch_size=50"]),
    "drqn": ("CartPoleNoVel", [*OFF, "algo.recurrent_hidden=8", "algo.seq_len=4"]),
}
COMMON = ["total_steps=300", "eval.every=150", "eval.episodes=1", "eval.max_episode_steps=50",
          "log.progress=false", "checkpoint.every=0"]
EXPORTED = ["dqn", "sac", "a2c", "trpo"]
# Loading a TorchScript file is what the test checks, deprecated or not.
pytestmark = pytest.mark.filterwarnings("ignore:`torch.jit.load` is deprecated")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One trained run dir per algorithm of ``CASES``, trained once for the module."""
    torch.set_num_threads(1)
    out = {}
    for algo, (env, extra) in CASES.items():
        run_dir = tmp_path_factory.mktemp(algo) / "run"
        summary = drlzoo.train([f"algo={algo}", f"env={env}", *extra, *COMMON,
                                f"hydra.run.dir={run_dir}"])
        assert summary["status"] == "completed"
        out[algo] = run_dir
    return out


def observations(policy: Any, n: int = 40) -> np.ndarray:
    """A batch of real observations of ``policy.env()``, from random actions."""
    env = policy.env()
    obs, _ = env.reset(seed=1)
    batch = [obs]
    while len(batch) < n:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()
        batch.append(obs)
    env.close()
    return np.stack(batch)


def assert_matches(got: np.ndarray, want: np.ndarray) -> float:
    assert got.shape == want.shape and got.dtype == want.dtype, (got.dtype, want.dtype)
    if want.dtype == np.int64:
        np.testing.assert_array_equal(got, want)
        return 0.0
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)
    return float(np.abs(got - want).max())


def error_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """``main(argv)`` must exit 2 with exactly one ``drlzoo: error:`` line on stderr."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("drlzoo: error: "), captured.err
    assert captured.out == ""
    return lines[0]


@pytest.mark.parametrize("algo", EXPORTED)
def test_onnx_and_torchscript_answer_as_predict(runs: dict[str, Path], algo: str,
                                                tmp_path: Path) -> None:
    run = runs[algo]
    policy = drlzoo.load(run, "last")
    batch = observations(policy)
    want = policy.predict(batch, deterministic=True)
    if algo == "a2c":  # the normalisation in the graph is not the identity
        norm = policy.agent.obs_norm
        assert norm is not None and float(norm.rms.count) > 100
        x = torch.as_tensor(batch)
        assert (norm(x) - x).abs().max() > 0.1

    ts = export(run, "torchscript", out=tmp_path / "policy.pt")
    module = torch.jit.load(str(ts))
    for rows in (batch, batch[:1]):  # the batch dimension is dynamic
        got = module(torch.as_tensor(rows)).numpy()
        assert_matches(got, policy.predict(rows, deterministic=True))
    ts_diff = assert_matches(module(torch.as_tensor(batch)).numpy(), want)
    print(f"{algo}: torchscript max |diff| {ts_diff:.3g}")

    ort = pytest.importorskip("onnxruntime")
    path = export(run, "onnx", "last")
    assert path == run / "export" / "policy.onnx"
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["obs"]
    onnx_diff = assert_matches(session.run(None, {"obs": batch})[0], want)
    one = session.run(None, {"obs": batch[:1]})[0]
    assert_matches(one, want[:1])
    print(f"{algo}: onnx max |diff| {onnx_diff:.3g}")
    meta = session.get_modelmeta().custom_metadata_map
    assert meta["drlzoo.algo"] == algo and meta["drlzoo.env"] == policy.config.env.id


def test_best_checkpoint_and_the_command_line(runs: dict[str, Path], tmp_path: Path) -> None:
    run = runs["sac"]
    out = tmp_path / "deep" / "sac_best.pt"
    proc = subprocess.run(
        [sys.executable, "-m", "drlzoo.export", f"run={run}", "format=torchscript",
         "checkpoint=best", f"out={out}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert str(out) in proc.stdout and out.is_file()
    assert proc.stderr == ""  # no exporter chatter
    policy = drlzoo.load(run, "best")
    batch = observations(policy, 8)
    got = torch.jit.load(str(out))(torch.as_tensor(batch)).numpy()
    assert_matches(got, policy.predict(batch))
    assert [p.name for p in out.parent.iterdir()] == [out.name]  # no temp file left


def test_an_existing_file_is_kept_unless_overwrite(runs: dict[str, Path],
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    run = runs["dqn"]
    path = run / "export" / "policy.pt"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"not a policy")
    line = error_line(capsys, [f"run={run}", "format=torchscript"])
    assert str(path) in line and "overwrite=true" in line
    assert path.read_bytes() == b"not a policy"
    main([f"run={run}", "format=torchscript", "overwrite=true"])
    assert "exported:" in capsys.readouterr().out
    assert path.read_bytes() != b"not a policy"
    torch.jit.load(str(path))
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]


def test_bad_input_is_one_error_line(runs: dict[str, Path], tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    run = runs["dqn"]
    line = error_line(capsys, [f"run={tmp_path / 'nope'}", "format=onnx"])
    assert "does not exist" in line and "nope" in line
    line = error_line(capsys, [f"run={run}", "format=tflite"])
    assert "'tflite'" in line and "onnx, torchscript" in line
    line = error_line(capsys, [f"run={run}"])
    assert line == "drlzoo: error: format=... is required; valid: onnx, torchscript"
    line = error_line(capsys, ["format=onnx"])
    assert line == "drlzoo: error: run=... is required (python -m drlzoo.export --help)"
    line = error_line(capsys, [f"run={run}", "format=onnx", "colour=blue"])
    assert line.startswith("drlzoo: error: unknown key 'colour'; valid: checkpoint, format")
    line = error_line(capsys, [f"run={run}", "format=onnx", "checkpoint=middle"])
    assert "'middle'" in line and "best, last" in line
    empty = tmp_path / "empty_run"
    (empty / "checkpoints").mkdir(parents=True)
    line = error_line(capsys, [f"run={empty}", "format=torchscript", "checkpoint=best"])
    assert "no checkpoint at" in line and "none" in line
    line = error_line(capsys, [f"run={run}", "format=onnx",
                               f"checkpoint={tmp_path / 'missing.pt'}"])
    assert "missing.pt" in line and "last, best" in line
    line = error_line(capsys, [f"run={runs['drqn']}", "format=torchscript"])
    assert "algo=drqn" in line and "recurrent" in line and "dqn" in line
    assert "drqn" not in exportable_algos() and {"a2c", "sac", "td3"} <= set(exportable_algos())
    assert not (empty / "export").exists() and not (runs["drqn"] / "export").exists()
    with pytest.raises(DrlzooError, match="format='keras'"):
        export(run, "keras")


def test_onnx_without_its_packages_is_one_error_line(
        runs: dict[str, Path], capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "onnxscript", None)  # import onnxscript -> ImportError
    line = error_line(capsys, [f"run={runs['dqn']}", "format=onnx", "out=x.onnx"])
    assert "onnxscript" in line and "drlzoo[export]" in line
    assert not os.path.exists("x.onnx")
