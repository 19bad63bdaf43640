"""``precision=``: bf16 autocast around the updates, fp32 master weights, and the log line
that says whether this machine multiplies bf16 natively (drlzoo/ops/precision.py)."""

from __future__ import annotations

import logging

import pytest
import torch
from torch import nn

from drlzoo.ops import precision
from drlzoo.ops.precision import describe, native_bf16, update_autocast

CPU = torch.device("cpu")


def test_bf16_runs_the_matmuls_in_bf16_and_keeps_fp32_weights_and_gradients() -> None:
    net = nn.Linear(8, 4)
    x = torch.randn(16, 8)
    with update_autocast("bf16", CPU):
        y = net(x)
        loss = nn.functional.mse_loss(y, torch.zeros(16, 4))
    assert y.dtype == torch.bfloat16
    assert loss.dtype == torch.float32  # autocast's fp32 list: the loss reduction
    loss.backward()
    assert net.weight.dtype == net.weight.grad.dtype == torch.float32
    # The product is the bf16 one: rounded operands, not fp32's result.
    with torch.no_grad():
        fp32 = net(x)
    assert not torch.equal(y.float(), fp32)
    assert torch.allclose(y.float(), fp32, atol=0.05, rtol=0.05)


def test_fp32_is_no_autocast_at_all() -> None:
    net = nn.Linear(8, 4)
    x = torch.randn(16, 8)
    with update_autocast("fp32", CPU):
        y = net(x)
    assert y.dtype == torch.float32 and torch.equal(y, net(x))


def test_native_bf16_on_this_cpu_matches_torchs_probes() -> None:
    amx, avx512_bf16 = torch.cpu._is_amx_tile_supported(), torch.cpu._is_avx512_bf16_supported()
    expected = "AMX" if amx else "AVX512-BF16" if avx512_bf16 else None
    assert native_bf16(CPU) == expected


@pytest.mark.parametrize("native", [None, "AMX"])
def test_the_log_line_says_what_runs_and_what_the_machine_has(
        native: str | None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(precision, "native_bf16", lambda device: native)
    cap = torch.backends.cpu.get_cpu_capability()
    level, line = describe("fp32", CPU)
    assert level == logging.INFO
    assert line == (f"precision fp32 (the CPU ({cap}) has no native bf16)" if native is None
                    else f"precision fp32 (the CPU ({cap}) has native bf16, AMX: precision=bf16 "
                         "runs the updates under bf16 autocast)")
    level, line = describe("bf16", CPU)
    if native is None:  # asked for where it is emulated: a warning
        assert level == logging.WARNING
        assert line == (f"precision=bf16 on the CPU ({cap}), which has no native bf16: "
                        "emulated, expect the updates slower than fp32")
    else:
        assert level == logging.INFO
        assert line == ("precision bf16: updates under bf16 autocast with fp32 weights "
                        "(native bf16: AMX)")
