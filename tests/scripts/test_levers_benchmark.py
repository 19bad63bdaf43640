"""benchmarks/levers.py end to end on a tiny spec: a revision against the working tree.

Against HEAD, a clean checkout's working tree is the same code, so the two sides must
compute the same bits; this is what makes the script's "same bits" column a check that
can fail (a lever that changes any tensor of the agent's state changes the hash)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "levers.py"
SPEC = "algo=dqn env=CartPole algo.batch_size=8 algo.hidden_sizes=[8]"


def one(spec: str, *extra: str) -> dict:
    out = subprocess.run([sys.executable, str(SCRIPT), "--one", spec, "--updates", "5", *extra],
                         capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_measurement_hashes_the_agent_state_reproducibly() -> None:
    a, b = one(SPEC), one(SPEC)
    assert a["hash"] == b["hash"] and a["ms"] > 0
    assert one(SPEC.replace("batch_size=8", "batch_size=9"))["hash"] != a["hash"]


def test_a_whole_run_hashes_its_final_checkpoint_reproducibly() -> None:
    """``--steps``: a whole training run; the hash covers the checkpoint, buffer included."""
    a, b = one(SPEC, "--steps", "400"), one(SPEC, "--steps", "400")
    assert a["hash"] == b["hash"] and a["ms"] > 0
    assert one(SPEC, "--steps", "404")["hash"] != a["hash"]  # one more transition stored


def test_head_against_a_clean_working_tree_is_the_same_bits(tmp_path: Path) -> None:
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.strip()
    if dirty:
        pytest.skip("the working tree has uncommitted changes: HEAD is not the same code")
    subprocess.run([sys.executable, str(SCRIPT), "--name", "t", "--base", "HEAD", "--specs",
                    SPEC, "--reps", "1", "--updates", "5", "--results", str(tmp_path)],
                   cwd=ROOT, check=True, capture_output=True, text=True)
    report = (tmp_path / "levers_t.md").read_text()
    row = next(line for line in report.splitlines() if line.startswith(f"| `{SPEC}`"))
    assert row.endswith("| yes |"), row


def test_the_paired_ratio_cancels_a_drift_between_reps() -> None:
    """The machine slows down 1.5x between reps 0 and 1; each rep's new side is 0.9x its
    base. The ratio of medians mixes the reps (1.05 / 1.25 here); the paired one is 0.9."""
    sys.path.insert(0, str(ROOT))
    from benchmarks.levers import paired_ratio

    base, new = [1.0, 1.5, 1.5], [0.9, 1.35, 1.35]
    assert paired_ratio(base, new) == pytest.approx(0.9)
    assert paired_ratio([2.0, 4.0, 1.0], [1.0, 4.0, 3.0]) == pytest.approx(1.0)
