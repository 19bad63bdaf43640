"""benchmarks/threads.py's pure parts: the command each process runs (pinned, its thread
count, no evaluation or checkpoint work in the timed run) and the report's medians."""

from __future__ import annotations

from benchmarks import threads


def test_the_command_pins_both_cores_and_sets_the_threads() -> None:
    cmd = threads.command("td3", 5000, 2, 1, "/tmp/x")
    assert cmd[:3] == ["taskset", "-c", "0,1"]
    for tok in ("threads=2", "seed=1", "total_steps=5000", "eval.every=0", "checkpoint.every=0",
                "hydra.run.dir=/tmp/x", "algo.hidden_sizes=[256,256]"):
        assert tok in cmd


def test_the_report_takes_medians_per_situation_and_setting() -> None:
    def run(situation: str, setting: str, rate: float) -> dict:
        return {"algo": "dqn", "situation": situation, "setting": setting,
                "steady_per_process": rate}
    runs = [run(sit, st, r) for sit in threads.SITUATIONS for st in threads.SETTINGS
            for r in (100.0, 300.0, 200.0)]
    runs[0]["steady_per_process"] = 1000.0   # single, threads 1: 1000, 300, 200 -> 300
    text = threads.render(runs, ["--algos", "dqn"])
    assert "| DQN, CartPole-v1 | one run | 300 | 200 | 200 |" in text
    assert "| DQN, CartPole-v1 | two runs at once | 200 (total 400) | 200 (total 400) | " \
           "200 (total 400) |" in text
