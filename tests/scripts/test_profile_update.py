"""benchmarks/profile_update.py on a tiny DQN: the shares partition the profiled time and
the FLOP count is the MLP's, so the "limit" column rests on a right count."""

from __future__ import annotations

from benchmarks import profile_update


def test_shares_partition_the_time_and_the_flops_are_the_networks() -> None:
    rec = profile_update.profile(["algo=dqn", "env=CartPole", "algo.batch_size=8",
                                  "algo.hidden_sizes=[16]", "algo.double=false"], updates=3)
    assert abs(sum(rec["shares"].values()) - 1.0) < 1e-9
    assert all(v >= 0 for v in rec["shares"].values())
    # Q-network 4 -> 16 -> 2 at batch 8: the online forward, its backward (input and weight
    # gradients, except the first layer's input gradient) and the target forward.
    fwd = 2 * 8 * (4 * 16 + 16 * 2)
    backward = 2 * 8 * (4 * 16) + 2 * 2 * 8 * (16 * 2)
    assert rec["gflop"] * 1e9 == fwd + backward + fwd
    assert rec["limit_ms"] > 0 and rec["update_ms"] > 0


def test_operators_fall_in_their_groups() -> None:
    assert profile_update.category("aten::addmm") == "matmul"
    assert profile_update.category("aten::_fused_adam_") == "optimizer"
    assert profile_update.category("aten::relu") == "elementwise"
    assert profile_update.category("autograd::engine::evaluate_function: AddmmBackward0") is None
