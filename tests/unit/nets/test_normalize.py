"""RunningMeanStd: its CPU path (NumPy views of the buffers) keeps the statistics bit for bit
those of the tensor arithmetic, for single samples and batches, and the moments are right."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from drlzoo.nets.normalize import RunningMeanStd


def tensor_update(rms: RunningMeanStd, x: torch.Tensor) -> None:
    """The tensor formula (Chan et al. 1979), as the CUDA path and earlier versions ran it."""
    x = x.to(torch.float64).reshape(-1, *rms.mean.shape)
    b_mean, b_var, n = x.mean(dim=0), x.var(dim=0, unbiased=False), x.shape[0]
    delta, total = b_mean - rms.mean, rms.count + n
    rms.mean += delta * n / total
    m2 = rms.var * rms.count + b_var * n + delta.pow(2) * rms.count * n / total
    rms.var.copy_(m2 / total)
    rms.count.copy_(total)


@pytest.mark.parametrize("shape,batches", [((4,), [1]), ((4,), [8]), ((), [1]), ((), [16]),
                                           ((3, 2), [1, 5, 2])])
@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_the_cpu_path_is_bitwise_the_tensor_formula(shape: tuple[int, ...], batches: list[int],
                                                    dtype: torch.dtype) -> None:
    fast, reference = RunningMeanStd(shape), RunningMeanStd(shape)
    g = torch.Generator().manual_seed(0)
    for step in range(2000):
        x = (torch.randn(batches[step % len(batches)], *shape, generator=g) * 3 + 1).to(dtype)
        fast.update(x)
        with torch.no_grad():
            tensor_update(reference, x)
    for key in ("mean", "var", "count"):
        assert torch.equal(getattr(fast, key), getattr(reference, key)), key


def test_the_moments_are_those_of_all_samples_seen() -> None:
    rms = RunningMeanStd((2,), epsilon=1e-12)
    data = np.random.default_rng(0).normal(2.0, 3.0, size=(500, 2))
    for chunk in np.split(data, [1, 2, 50, 51, 300]):  # single samples and batches
        rms.update(torch.from_numpy(chunk).float())
    f32 = data.astype(np.float32).astype(np.float64)
    np.testing.assert_allclose(rms.mean.numpy(), f32.mean(0), rtol=1e-10)
    np.testing.assert_allclose(rms.var.numpy(), f32.var(0), rtol=1e-10)
    assert rms.count.item() == pytest.approx(500, abs=1e-9)


def test_frozen_statistics_do_not_move() -> None:
    rms = RunningMeanStd((3,))
    rms.frozen = True
    rms.update(torch.ones(4, 3))
    assert torch.equal(rms.mean, torch.zeros(3, dtype=torch.float64))
    assert torch.equal(rms.var, torch.ones(3, dtype=torch.float64))
