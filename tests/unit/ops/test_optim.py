"""optim.ClippedRMSprop and optim.FlatAdam against torch's clip_grad_norm_, RMSprop and Adam;
flat-buffer views."""

from __future__ import annotations

import copy

import pytest
import torch
from torch import nn

from drlzoo.ops.optim import ClippedRMSprop, FlatAdam, flatten_parameters


def nets(seed: int = 0) -> tuple[nn.Module, nn.Module]:
    torch.manual_seed(seed)
    policy = nn.Sequential(nn.Linear(4, 16), nn.Tanh(), nn.Linear(16, 2))
    value = nn.Sequential(nn.Linear(4, 16), nn.Tanh(), nn.Linear(16, 1))
    return policy, value


def loss_of(policy: nn.Module, value: nn.Module, x: torch.Tensor) -> torch.Tensor:
    return policy(x).pow(2).sum() + 3.0 * value(x).pow(2).mean()


@pytest.mark.parametrize("max_norm", [0.5, 1e6, None])  # clipping active, inactive, off
def test_matches_clip_grad_norm_and_torch_rmsprop(max_norm: float | None) -> None:
    policy, value = nets()
    ref_policy, ref_value = copy.deepcopy(policy), copy.deepcopy(value)
    ref_params = [*ref_policy.parameters(), *ref_value.parameters()]
    ref_opt = torch.optim.RMSprop(ref_params, lr=7e-4, alpha=0.99, eps=1e-5)
    opt = ClippedRMSprop([*policy.parameters(), *value.parameters()], lr=7e-4, alpha=0.99,
                         eps=1e-5, max_grad_norm=max_norm)
    gen = torch.Generator().manual_seed(1)
    for _ in range(20):
        x = torch.randn(8, 4, generator=gen) * 5
        ref_opt.zero_grad()
        loss_of(ref_policy, ref_value, x).backward()
        if max_norm is not None:
            ref_norm = nn.utils.clip_grad_norm_(ref_params, max_norm)
        else:
            ref_norm = torch.linalg.vector_norm(torch.stack([p.grad.norm() for p in ref_params]))
        ref_opt.step()
        opt.zero_grad()
        loss_of(policy, value, x).backward()
        norm = opt.step()
        torch.testing.assert_close(norm, ref_norm, rtol=1e-5, atol=0)
    for p, q in zip([*policy.parameters(), *value.parameters()], ref_params, strict=True):
        torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-7)
    if max_norm == 0.5:  # the test must have exercised clipping
        assert ref_norm > 0.5


def test_flatten_keeps_values_and_makes_views() -> None:
    policy, _ = nets()
    before = [p.detach().clone() for p in policy.parameters()]
    flat, grads = flatten_parameters(policy.parameters())
    assert flat.numel() == sum(b.numel() for b in before)
    for p, b in zip(policy.parameters(), before, strict=True):
        assert torch.equal(p, b)
    flat.add_(1.0)  # a write through the buffer is a write to the parameters
    for p, b in zip(policy.parameters(), before, strict=True):
        assert torch.equal(p, b + 1.0)
    policy(torch.ones(3, 4)).sum().backward()  # autograd accumulates into the flat grads
    assert grads.abs().sum() > 0
    assert torch.equal(torch.cat([p.grad.reshape(-1) for p in policy.parameters()]), grads)


def test_state_dict_round_trip_and_module_loading_keeps_views() -> None:
    policy, value = nets()
    opt = ClippedRMSprop([*policy.parameters(), *value.parameters()], lr=1e-3,
                         max_grad_norm=0.5)
    x = torch.randn(8, 4)
    for _ in range(3):
        opt.zero_grad()
        loss_of(policy, value, x).backward()
        opt.step()
    saved_opt, saved_policy = opt.state_dict(), copy.deepcopy(policy.state_dict())

    policy2, value2 = nets(seed=5)
    opt2 = ClippedRMSprop([*policy2.parameters(), *value2.parameters()], lr=1e-3,
                          max_grad_norm=0.5)
    opt2.load_state_dict(saved_opt)
    policy2.load_state_dict(saved_policy)  # copies in place: the views survive
    value2.load_state_dict(value.state_dict())
    assert torch.equal(opt2.square_avg, opt.square_avg) and opt2.steps == 3
    opt.zero_grad()
    opt2.zero_grad()
    loss_of(policy, value, x).backward()
    loss_of(policy2, value2, x).backward()
    opt.step()
    opt2.step()
    assert torch.equal(opt.flat, opt2.flat)


def test_errors_name_the_problem() -> None:
    policy, value = nets()
    opt = ClippedRMSprop(list(policy.parameters()), lr=1e-3)
    with pytest.raises(ValueError, match="saved statistics hold"):
        opt.load_state_dict({"square_avg": torch.zeros(3), "steps": 0})
    with pytest.raises(ValueError, match="no 'square_avg'"):
        opt.load_state_dict(torch.optim.RMSprop(value.parameters()).state_dict())
    next(policy.parameters()).grad = None  # what zero_grad(set_to_none=True) would do
    with pytest.raises(RuntimeError, match="no longer lives in the flat buffer"):
        opt.step()
    with pytest.raises(ValueError, match="max_grad_norm must be positive"):
        ClippedRMSprop(list(value.parameters()), lr=1e-3, max_grad_norm=0.0)
    with pytest.raises(ValueError, match="listed twice"):
        flatten_parameters([*value.parameters(), next(value.parameters())])
    with pytest.raises(ValueError, match="lr > 0"):
        ClippedRMSprop(list(value.parameters()), lr=0.0)


def test_shared_memory_keeps_the_views_and_a_copy_steps_the_shared_parameters() -> None:
    """A3C's use (Sec. 4, "shared RMSProp"): after ``share_memory_`` the parameters still are
    views of the (now shared) flat buffer; an optimizer over another copy of the networks
    that ``use_shared`` those tensors applies its own gradient to them and leaves its copy
    alone until ``sync``."""
    policy, value = nets()
    opt = ClippedRMSprop([*policy.parameters(), *value.parameters()], lr=1e-2)
    with pytest.raises(RuntimeError, match="share_memory_"):
        opt.shared_tensors()
    opt.share_memory_()
    shared = opt.shared_tensors()
    assert all(t.is_shared() for t in shared.values())
    assert next(policy.parameters()).is_shared()
    x = torch.randn(8, 4)
    opt.zero_grad()
    loss_of(policy, value, x).backward()
    opt.step()  # the views survived the move: no "no longer lives in the flat buffer"
    assert torch.equal(torch.cat([p.detach().reshape(-1) for p in policy.parameters()]),
                       opt.flat[: sum(p.numel() for p in policy.parameters())])

    policy2, value2 = nets(seed=5)  # a worker's copy theta'
    worker = ClippedRMSprop([*policy2.parameters(), *value2.parameters()], lr=1e-2)
    worker.use_shared(shared)
    worker.sync()
    assert torch.equal(worker.local, opt.flat)
    reference = copy.deepcopy(opt.square_avg), opt.flat.clone()
    worker.zero_grad()
    loss_of(policy2, value2, x).backward()
    worker.step()
    assert opt.steps == worker.steps == 2  # one step count
    assert not torch.equal(opt.flat, reference[1]) and torch.equal(worker.local, reference[1])
    assert not torch.equal(opt.square_avg, reference[0])
    worker.sync()
    assert torch.equal(worker.local, opt.flat)
    with pytest.raises(ValueError, match="the shared parameters hold"):
        ClippedRMSprop(list(value.parameters()), lr=1e-3).use_shared(shared)


# -- FlatAdam ----------------------------------------------------------------------------------
def adam_pair(weight_decay: float = 0.0) -> tuple[nn.Module, torch.optim.Adam, nn.Module,
                                                  FlatAdam]:
    """The same network twice: one under torch's fused Adam, one under FlatAdam. Widths
    that are no multiple of the kernels' vector width (8 or 16 floats), so each tensor's
    tail goes through the kernel's scalar code, as it does for TD3's 400-300 layers."""
    torch.manual_seed(0)
    ref = nn.Sequential(nn.Linear(4, 37), nn.Tanh(), nn.Linear(37, 3))
    net = copy.deepcopy(ref)
    ref_opt = torch.optim.Adam(ref.parameters(), lr=3e-3, eps=1e-5, weight_decay=weight_decay,
                               fused=True)
    return ref, ref_opt, net, FlatAdam(net.parameters(), lr=3e-3, eps=1e-5,
                                       weight_decay=weight_decay)


def adam_steps(net: nn.Module, opt: torch.optim.Adam | FlatAdam, steps: int, seed: int) -> None:
    gen = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        opt.zero_grad(set_to_none=True)
        net(torch.randn(8, 4, generator=gen) * 5).pow(2).sum().backward()
        opt.step()


def assert_same_parameters(a: nn.Module, b: nn.Module) -> None:
    for p, q in zip(a.parameters(), b.parameters(), strict=True):
        assert torch.equal(p, q)


@pytest.mark.parametrize("weight_decay", [0.0, 0.01])
def test_flat_adam_takes_torch_fused_adams_steps_bitwise(weight_decay: float) -> None:
    ref, ref_opt, net, opt = adam_pair(weight_decay)
    adam_steps(ref, ref_opt, 30, seed=1)
    adam_steps(net, opt, 30, seed=1)
    assert_same_parameters(ref, net)
    torch.manual_seed(0)
    start = nn.Sequential(nn.Linear(4, 37), nn.Tanh(), nn.Linear(37, 3))
    assert not torch.equal(next(ref.parameters()), next(start.parameters()))  # it moved


def test_flat_adam_state_dict_is_torch_adams_and_loads_both_ways() -> None:
    ref, ref_opt, net, opt = adam_pair()
    assert opt.state_dict()["state"] == {} == ref_opt.state_dict()["state"]  # before a step
    adam_steps(ref, ref_opt, 5, seed=1)
    adam_steps(net, opt, 5, seed=1)
    mine, theirs = opt.state_dict(), ref_opt.state_dict()
    assert mine["param_groups"] == theirs["param_groups"]
    assert mine["state"].keys() == theirs["state"].keys()
    for k, entry in theirs["state"].items():
        assert entry.keys() == mine["state"][k].keys()
        for name, t in entry.items():
            ours = mine["state"][k][name]
            assert torch.equal(t, ours) and t.dtype == ours.dtype
    # Cross-load (lr 1.0 at construction: load_state_dict restores 3e-3) and continue.
    ref2, net2 = copy.deepcopy(ref), copy.deepcopy(net)
    torch_from_flat = torch.optim.Adam(ref2.parameters(), lr=1.0, fused=True)
    torch_from_flat.load_state_dict(mine)
    flat_from_torch = FlatAdam(net2.parameters(), lr=1.0)
    flat_from_torch.load_state_dict(theirs)
    assert flat_from_torch.param_groups[0]["lr"] == 3e-3
    for n, o in ((ref, ref_opt), (net, opt), (ref2, torch_from_flat), (net2, flat_from_torch)):
        adam_steps(n, o, 5, seed=2)
    for other in (net, ref2, net2):
        assert_same_parameters(ref, other)


def test_flat_adam_clips_the_global_norm_bitwise_as_clip_grad_norm_does() -> None:
    ref, ref_opt, net, opt = adam_pair()
    x = torch.randn(8, 4) * 5
    for n, o in ((ref, ref_opt), (net, opt)):
        o.zero_grad()
        n(x).pow(2).sum().backward()
    ref_norm = nn.utils.clip_grad_norm_(ref.parameters(), 0.5)
    norm = opt.clip_grad_norm_(0.5)
    assert ref_norm > 0.5  # clipping is active
    assert torch.equal(norm, ref_norm)
    for p, q in zip(ref.parameters(), net.parameters(), strict=True):
        assert torch.equal(p.grad, q.grad)
    total = torch.linalg.vector_norm(torch.cat([q.grad.reshape(-1) for q in net.parameters()]))
    torch.testing.assert_close(total, torch.tensor(0.5), rtol=1e-5, atol=0)


def test_flat_adam_uses_a_gradient_that_replaced_its_view() -> None:
    """``module.zero_grad(set_to_none=True)`` and a new backward give a parameter a gradient
    outside the flat buffer; the next step must still use it (and the views come back)."""
    ref, ref_opt, net, opt = adam_pair()
    x = torch.randn(8, 4)
    for n, o in ((ref, ref_opt), (net, opt)):
        n.zero_grad(set_to_none=True)
        n(x).pow(2).sum().backward()
        o.step()
    assert_same_parameters(ref, net)
    assert all(p.grad is not None and p.grad.data_ptr() >= opt.grads.data_ptr()
               for p in net.parameters())


def test_flat_adam_refuses_a_moved_parameter_and_a_foreign_state() -> None:
    _, _, net, opt = adam_pair()
    other, _ = nets()
    with pytest.raises(ValueError, match="over 2 tensors, this one 1 over 4"):
        opt.load_state_dict(torch.optim.Adam([*other.parameters()][:2]).state_dict())
    next(net.parameters()).data = torch.zeros(37, 4)  # what module.to() does
    with pytest.raises(RuntimeError, match="no longer lives in the flat buffer"):
        opt.step()
