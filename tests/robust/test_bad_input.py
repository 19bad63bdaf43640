"""Bad checkpoints and hostile conditions: one clear error line, and the last good checkpoint
is never damaged (issue 3)."""

from __future__ import annotations

import ctypes
import json
import os
import resource
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest
import torch

from drlzoo.runs.checkpoint import first_nonfinite
from tests.robust.common import EVALUATE, FAULT, REPO, SMALL_SAC, TRAIN, cli, load, run

SHORT = [a for a in SMALL_SAC if not a.startswith("total_steps")] + ["total_steps=1000"]


@pytest.fixture(scope="module")
def good_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 1000-step run with its checkpoint."""
    run_dir = tmp_path_factory.mktemp("good") / "run"
    proc = cli([*TRAIN, *SHORT, f"hydra.run.dir={run_dir}"], cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    return run_dir


@pytest.fixture
def run_dir(good_run: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "run"
    shutil.copytree(good_run, copy)
    return copy


def ckpt(run_dir: Path) -> Path:
    return run_dir / "checkpoints" / "last.pt"


def one_error(proc: subprocess.CompletedProcess[str], expected: str, code: int = 2) -> str:
    out = proc.stdout + proc.stderr
    errors = [line for line in out.splitlines() if line.startswith("drlzoo: error:")]
    assert proc.returncode == code, out
    assert len(errors) == 1 and expected in errors[0], out
    assert "Traceback" not in out, out
    return errors[0]


def resume(run_dir: Path, *extra: str, **kw: object) -> subprocess.CompletedProcess[str]:
    return cli([*TRAIN, f"resume={run_dir}", *extra], cwd=run_dir.parent, **kw)  # type: ignore[arg-type]


def test_missing_checkpoint(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    one_error(resume(tmp_path / "empty"), "no checkpoint at")
    one_error(cli([*EVALUATE, f"run={tmp_path / 'empty'}"], cwd=tmp_path), "no checkpoint at")


def test_truncated_checkpoint(run_dir: Path) -> None:
    data = ckpt(run_dir).read_bytes()
    ckpt(run_dir).write_bytes(data[: len(data) // 2])
    expected = "is truncated or not a checkpoint"
    one_error(resume(run_dir), expected)
    one_error(cli([*TRAIN, *SHORT, f"hydra.run.dir={run_dir}"], cwd=REPO), expected)
    one_error(cli([*EVALUATE, f"run={run_dir}"], cwd=REPO), expected)


def test_corrupted_checkpoint(run_dir: Path) -> None:
    # Flip bytes inside the largest stored tensor (the zip entry of the most bytes): torch.load
    # alone would load the garbage silently. (Not "the middle of the file": where that falls
    # depends on how long the stored config is.)
    data = bytearray(ckpt(run_dir).read_bytes())
    with zipfile.ZipFile(ckpt(run_dir)) as z:
        entry = max(z.infolist(), key=lambda i: i.file_size)
    assert entry.compress_type == zipfile.ZIP_STORED and entry.file_size >= 256
    # The entry's data follows its 30-byte local header, name and extra field.
    name_len, extra_len = struct.unpack("<HH", data[entry.header_offset + 26:
                                                    entry.header_offset + 30])
    middle = entry.header_offset + 30 + name_len + extra_len + entry.file_size // 2
    data[middle : middle + 64] = bytes(b ^ 0xFF for b in data[middle : middle + 64])
    ckpt(run_dir).write_bytes(bytes(data))
    one_error(resume(run_dir), "is corrupted: checksum mismatch in entry")
    one_error(cli([*EVALUATE, f"run={run_dir}"], cwd=REPO), "is corrupted")


@pytest.mark.parametrize("override,asked", [
    ("algo=td3", "this command asks for algo=td3 env=Pendulum-v1"),
    ("env=MountainCarContinuous", "this command asks for algo=sac env=MountainCarContinuous-v0"),
])
def test_checkpoint_from_another_algo_or_env(run_dir: Path, override: str, asked: str) -> None:
    before = ckpt(run_dir).read_bytes()
    args = [a for a in SHORT if not a.startswith(override.split("=")[0] + "=")]
    same_dir = cli([*TRAIN, *args, override, f"hydra.run.dir={run_dir}"], cwd=REPO)
    line = one_error(same_dir, asked)
    assert "holds a run of algo=sac env=Pendulum-v1" in line
    one_error(resume(run_dir, override), asked)
    assert ckpt(run_dir).read_bytes() == before


def test_changed_config_is_refused_naming_the_keys(run_dir: Path) -> None:
    proc = cli([*TRAIN, *SHORT, "algo.gamma=0.9", "seed=3", f"hydra.run.dir={run_dir}"],
               cwd=REPO)
    line = one_error(proc, "the config differs from the run in")
    assert "algo.gamma: 0.99 -> 0.9" in line and "seed: 0 -> 3" in line
    one_error(resume(run_dir, "algo.tau=0.1"), "algo.tau: 0.005 -> 0.1")
    one_error(resume(run_dir, "total_steps=500"), "total_steps=500 is below the 1000 steps")


def _drop_dac_override() -> None:
    """Make root obey file permissions in the child (CAP_DAC_OVERRIDE/READ_SEARCH dropped
    from its bounding set), so that a read-only run dir is read-only for it too."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def test_run_dir_that_is_not_writable(run_dir: Path) -> None:
    before = ckpt(run_dir).read_bytes()
    for d in (run_dir, run_dir / "checkpoints"):
        d.chmod(0o555)
    try:
        preexec = _drop_dac_override if os.geteuid() == 0 else None
        # A real process, not a fork: the dropped capabilities take effect at its exec.
        proc = run([*TRAIN, f"resume={run_dir}", "total_steps=2000"], cwd=run_dir.parent,
                   preexec_fn=preexec)
    finally:
        for d in (run_dir, run_dir / "checkpoints"):
            d.chmod(0o755)
    one_error(proc, f"run dir {run_dir} is not writable: [Errno 13] Permission denied")
    assert ckpt(run_dir).read_bytes() == before


def test_write_error_during_a_checkpoint_keeps_the_last_good_one(run_dir: Path) -> None:
    """A full disk, simulated by the kernel: RLIMIT_FSIZE makes any write beyond the limit
    fail (EFBIG). The first checkpoint of the resumed run is larger than the existing one
    (its buffer holds 1000 more transitions), so it fails mid-write."""
    before = ckpt(run_dir).read_bytes()
    limit = len(before) + 8192

    def small_disk() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = resume(run_dir, "total_steps=3000", preexec_fn=small_disk)
    line = one_error(proc, "could not write checkpoint", code=1)
    assert "File too large" in line and f"the previous checkpoint {ckpt(run_dir)} is intact" in line
    assert ckpt(run_dir).read_bytes() == before
    assert not list((run_dir / "checkpoints").glob("*.tmp"))
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and "could not write checkpoint" in summary["error"]
    # Space freed: the same command resumes from the intact checkpoint.
    again = resume(run_dir, "total_steps=3000")
    assert again.returncode == 0, again.stderr
    assert load(run_dir)["loop"]["counters"]["step"] == 3000


def test_nan_loss_stops_the_run_with_a_named_error(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    # Updates start at step 500, one per step: update 800 happens at step 1299, after
    # the step-1000 checkpoint.
    proc = run([*FAULT, "nan-loss=800", *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    line = one_error(proc, "non-finite loss: loss/critic = nan at step 1299 (gradient step 800)",
                     code=1)
    assert f"the last good checkpoint is {ckpt(run_dir)}" in line
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["steps_done"] == 1299
    state = load(run_dir)
    assert state["loop"]["counters"]["step"] == 1000
    assert first_nonfinite(state["agent"]) is None  # nothing poisoned was saved


class _CreatesFile:
    """Unpickling this object opens (creates) a file: stands for arbitrary code."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (self.path, "w"))


def test_a_checkpoint_carrying_a_pickled_object_is_refused(run_dir: Path, tmp_path: Path) -> None:
    state = load(run_dir)
    # The exploit is real: a plain torch.load of such a file creates the file.
    proof = tmp_path / "proof"
    torch.save({**state, "agent": _CreatesFile(proof)}, tmp_path / "evil.pt")
    torch.load(tmp_path / "evil.pt", weights_only=False)
    assert proof.exists()

    marker = tmp_path / "pwned"
    torch.save({**state, "agent": _CreatesFile(marker)}, ckpt(run_dir))
    expected = "refusing to load"
    one_error(cli([*TRAIN, *SHORT, f"hydra.run.dir={run_dir}"], cwd=REPO), expected)
    one_error(resume(run_dir, "total_steps=2000"), expected)
    one_error(cli([*EVALUATE, f"run={run_dir}"], cwd=REPO), expected)
    assert not marker.exists()


def test_nan_loss_with_prioritized_replay_is_named_before_it_reaches_the_sum_tree(
    tmp_path: Path,
) -> None:
    """A NaN TD error must not reach the sum tree (which raises a bare ValueError): the
    finiteness check comes first, and the run fails with the named error and a summary."""
    run_dir = tmp_path / "run"
    args = ["algo=per_dqn", "env=CartPole", "total_steps=3000", "algo.learning_starts=500",
            "algo.buffer_size=5000", "algo.train_freq=1", "algo.gradient_steps=1",
            "eval.every=0", "threads=1",
            "log.progress=false"]
    proc = run([*FAULT, "nan-loss=100", *args, f"hydra.run.dir={run_dir}"], cwd=REPO)
    one_error(proc, "non-finite loss: loss/critic = nan at step 599 (gradient step 100)",
              code=1)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and "non-finite loss" in summary["error"]
