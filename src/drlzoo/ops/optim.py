"""Parameters in one flat buffer, and RMSprop and Adam with gradient-norm clipping over it.

A2C's update (Mnih et al. 2016) is one small step: ~10k parameters in a dozen tensors. At
that size the per-call machinery of ``torch.optim`` (profiler and hook wrappers, dynamo
guards, grouping tensors by device and dtype) and ``clip_grad_norm_`` (one norm per tensor,
then a norm of the norms) costs several times the arithmetic. With every parameter and
every gradient a *view* into one contiguous tensor, clipping and the RMSprop step are about
ten tensor operations, each on one tensor.

Adam is the same story for every replay agent (DQN's family, DDPG, TD3, SAC, NAF, DRQN)
and PPO: ``FlatAdam`` calls torch's fused Adam kernel directly, with its tensor lists built once,
where ``torch.optim.Adam(fused=True)`` spends ~0.4 ms per step in Python before it gets
there; zeroing the gradients is one kernel on the flat buffer.

The same layout is what A3C's Hogwild workers need: the shared parameters and the shared
RMSprop statistics (the paper's "shared RMSProp", Sec. 4 and Supplementary 7) are then one
tensor each to ``share_memory_()``. A worker's optimizer (``use_shared``) keeps its own
networks as the local copy theta' that gradients are computed at, and steps the shared theta.

The views are kept as long as nothing replaces a parameter's ``.data`` (``module.to(...)``
after construction) or a gradient (``zero_grad(set_to_none=True)``, ``p.grad = None``);
``ClippedRMSprop`` checks that on every step and says so if it was broken.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor, nn


def flatten_parameters(params: Iterable[Tensor]) -> tuple[Tensor, Tensor]:
    """Move the parameters' values into one flat tensor and give each parameter a gradient
    that is a view into a second one; returns ``(flat_params, flat_grads)``.

    Values are unchanged. Afterwards autograd accumulates every gradient in place into
    ``flat_grads`` (a gradient that exists is added to, not replaced), so zero it with
    ``flat_grads.zero_()``, never by setting gradients to ``None``."""
    params = list(params)
    if not params:
        raise ValueError("flatten_parameters: no parameters")
    dtype, device = params[0].dtype, params[0].device
    for p in params:
        if p.dtype != dtype or p.device != device:
            raise ValueError("flatten_parameters: parameters must share one dtype and device, "
                             f"got {p.dtype} on {p.device} and {dtype} on {device}")
    if len({id(p) for p in params}) != len(params):
        raise ValueError("flatten_parameters: a parameter is listed twice")
    flat = torch.cat([p.detach().reshape(-1) for p in params])
    grads = torch.zeros_like(flat)
    offset = 0
    for p in params:
        n = p.numel()
        p.data = flat[offset : offset + n].view_as(p)
        p.grad = grads[offset : offset + n].view_as(p)
        offset += n
    return flat, grads


class ClippedRMSprop:
    """RMSprop (Tieleman & Hinton 2012) on gradients clipped to a global norm, as A2C/A3C
    use it (Mnih et al. 2016; OpenAI baselines, SB3), over parameters flattened by
    ``flatten_parameters``:

        g <- g * min(1, max_grad_norm / (||g||_2 + 1e-6))
        v <- alpha * v + (1 - alpha) * g^2
        theta <- theta - lr * g / (sqrt(v) + eps)

    The same update, operation for operation, as ``clip_grad_norm_`` followed by
    ``torch.optim.RMSprop(lr, alpha, eps)`` (no momentum, not centred); only the norm is
    taken over the flat vector rather than as a norm of per-tensor norms, so it can differ
    in the last bit. ``max_grad_norm=None`` does not clip.

    Sharing (A3C, Mnih et al. 2016, Sec. 4 and Supplementary 7: one set of RMSProp statistics
    for all actor-learners): ``share_memory_()`` moves theta (``flat``), the statistics
    ``square_avg`` and the step count into shared memory, and ``shared_tensors()`` hands them
    to another process. There ``use_shared(...)`` makes an optimizer over that process's own
    copy of the networks step them: its ``step()`` applies the gradient computed at the copy
    to the shared theta, and ``sync()`` copies theta back into the copy. The step count is a
    tensor for that reason (an ``int`` would be private to each process); concurrent
    increments are not locked (Hogwild), so a rare race may lose one. RMSprop has no bias
    correction that would depend on it.
    """

    def __init__(
        self, params: Iterable[nn.Parameter], lr: float, alpha: float = 0.99,
        eps: float = 1e-8, max_grad_norm: float | None = None,
    ) -> None:
        if lr <= 0 or not 0 <= alpha < 1 or eps < 0:
            raise ValueError(f"ClippedRMSprop: need lr > 0, 0 <= alpha < 1, eps >= 0; got "
                             f"lr={lr}, alpha={alpha}, eps={eps}")
        if max_grad_norm is not None and max_grad_norm <= 0:
            raise ValueError(f"ClippedRMSprop: max_grad_norm must be positive or None, "
                             f"got {max_grad_norm}")
        self.params = list(params)
        self.lr, self.alpha, self.eps, self.max_grad_norm = lr, alpha, eps, max_grad_norm
        self.flat, self.grads = flatten_parameters(self.params)
        # The buffer the parameters are views of; ``flat`` (what ``step`` updates) is the same
        # tensor unless ``use_shared`` pointed it at another process's parameters.
        self.local = self.flat
        self.square_avg = torch.zeros_like(self.flat)
        self.step_count = torch.zeros((), dtype=torch.int64)
        self._views = [(p.data_ptr(), p.grad) for p in self.params]

    @property
    def steps(self) -> int:
        return int(self.step_count)

    def zero_grad(self) -> None:
        self.grads.zero_()

    def share_memory_(self) -> ClippedRMSprop:
        """Move the parameters, the statistics and the step count into shared memory, in
        place (the parameters stay views of ``flat``). Call it before any other process
        starts: statistics created later, lazily, would be private to each process."""
        for t in (self.flat, self.square_avg, self.step_count):
            t.share_memory_()
        # The storage moved: the parameters point into the shared copy now.
        self._views = [(p.data_ptr(), p.grad) for p in self.params]
        return self

    def shared_tensors(self) -> dict[str, Tensor]:
        """What another process needs to step the same parameters (``use_shared``); passed
        to a ``torch.multiprocessing`` process, these arrive as handles to the same memory."""
        if not all(t.is_shared() for t in (self.flat, self.square_avg, self.step_count)):
            raise RuntimeError("ClippedRMSprop: call share_memory_() before shared_tensors()")
        return {"flat": self.flat, "square_avg": self.square_avg, "step_count": self.step_count}

    def use_shared(self, shared: dict[str, Tensor]) -> None:
        """Step ``shared`` (another optimizer's ``shared_tensors()``) from now on: this
        optimizer's parameters become a local copy whose gradients ``step`` applies to the
        shared ones, with the shared statistics (an A3C worker, Algorithm S3)."""
        flat = shared["flat"]
        if flat.shape != self.local.shape or flat.dtype != self.local.dtype:
            raise ValueError(f"ClippedRMSprop.use_shared: the shared parameters hold "
                             f"{flat.numel()} values, these parameters {self.local.numel()}")
        self.flat, self.square_avg = flat, shared["square_avg"]
        self.step_count = shared["step_count"]

    def sync(self) -> None:
        """Copy the parameters ``step`` updates into the parameters gradients are computed
        at (a no-op unless ``use_shared``: then they are the same tensor)."""
        if self.local is not self.flat:
            self.local.copy_(self.flat)

    def _check_views(self) -> None:
        for p, (ptr, grad) in zip(self.params, self._views, strict=True):
            if p.grad is not grad or p.data_ptr() != ptr:
                raise RuntimeError(
                    "ClippedRMSprop: a parameter or its gradient no longer lives in the flat "
                    "buffer (was the module moved with .to() after the optimizer was built, "
                    "or a gradient set to None, e.g. by zero_grad(set_to_none=True)?)"
                )

    def step(self) -> Tensor:
        """Clip, then one RMSprop step of ``flat`` with the parameters' gradients (after
        ``use_shared``: the local copy's gradient applied to the shared parameters, Hogwild,
        no lock); returns the gradient norm before clipping. (No ``no_grad`` needed: the flat
        tensors are not part of any autograd graph.)"""
        self._check_views()
        g = self.grads
        norm = torch.linalg.vector_norm(g)
        if self.max_grad_norm is not None:
            g.mul_((self.max_grad_norm / (norm + 1e-6)).clamp_(max=1.0))
        self.square_avg.mul_(self.alpha).addcmul_(g, g, value=1 - self.alpha)
        self.flat.addcdiv_(g, self.square_avg.sqrt().add_(self.eps), value=-self.lr)
        self.step_count.add_(1)
        return norm

    def state_dict(self) -> dict[str, Any]:
        return {"square_avg": self.square_avg.clone(), "steps": self.steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if "square_avg" not in state:
            raise ValueError(
                "ClippedRMSprop: this optimizer state has no 'square_avg' (keys: "
                f"{sorted(state)}); a torch.optim state from an older drlzoo A2C checkpoint "
                "cannot be continued, start the run afresh"
            )
        square_avg = state["square_avg"]
        if square_avg.shape != self.square_avg.shape:
            raise ValueError(
                f"ClippedRMSprop: saved statistics hold {square_avg.numel()} values, these "
                f"parameters {self.square_avg.numel()} (a different network?)"
            )
        self.square_avg.copy_(square_avg)
        self.step_count.fill_(int(state["steps"]))


class FlatAdam:
    """Adam (Kingma & Ba 2015, Algorithm 1) over parameters flattened by
    ``flatten_parameters``, with optional clipping of the global gradient norm:

        g     <- g * min(1, max_norm / (||g||_2 + 1e-6))          (``clip_grad_norm_``)
        g     <- g + weight_decay * theta                          (L2, as torch's Adam)
        m     <- beta1 * m + (1 - beta1) * g
        v     <- beta2 * v + (1 - beta2) * g^2
        theta <- theta - lr * (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + eps)

    A drop-in for ``torch.optim.Adam(params, lr, betas, eps, weight_decay, fused=True)``
    in what the agents use (``zero_grad``, ``step``, ``param_groups[0]["lr"]`` for
    schedules, ``state_dict``/``load_state_dict``). The step is the same fused kernel, called
    directly with lists prepared once, so it is bitwise the step torch's Adam takes, and
    ``clip_grad_norm_`` is bitwise ``torch.nn.utils.clip_grad_norm_`` (both tested): a run
    repeats the run it would have been with ``torch.optim``. ``state_dict`` has torch's
    layout, so checkpoints load either way.

    One difference: torch's Adam skips a parameter whose gradient is ``None``; here every
    parameter is stepped every time (with a zero gradient if no loss reached it), which is
    the same for the agents' losses, as each reaches every parameter of its optimizer.

    A gradient replaced after construction (``module.zero_grad(set_to_none=True)``, as
    the tests' gradient probes do, then a new backward) is copied back into the flat
    buffer at the next ``step``; a parameter whose ``.data`` was replaced (``module.to``
    after construction) is an error.
    """

    def __init__(self, params: Iterable[Tensor], lr: float,
                 betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8,
                 weight_decay: float = 0.0) -> None:
        if lr < 0 or eps < 0 or weight_decay < 0 or not all(0 <= b < 1 for b in betas):
            raise ValueError(f"FlatAdam: need lr, eps, weight_decay >= 0 and betas in [0, 1); "
                             f"got lr={lr}, betas={betas}, eps={eps}, "
                             f"weight_decay={weight_decay}")
        self.params = list(params)
        self.flat, self.grads = flatten_parameters(self.params)
        self.exp_avg = torch.zeros_like(self.flat)
        self.exp_avg_sq = torch.zeros_like(self.flat)
        # torch's fused Adam counts steps in a float32 tensor on the parameters' device.
        self.step_count = torch.zeros((), dtype=torch.float32, device=self.flat.device)
        self.param_groups: list[dict[str, Any]] = [{
            "lr": lr, "betas": tuple(betas), "eps": eps, "weight_decay": weight_decay,
            "amsgrad": False, "maximize": False, "foreach": None, "capturable": False,
            "differentiable": False, "fused": True, "decoupled_weight_decay": False,
        }]
        self._ptrs = [p.data_ptr() for p in self.params]
        self._views: list[Tensor] = [p.grad for p in self.params]  # type: ignore[misc]
        self._offsets = [0]
        for p in self.params:
            self._offsets.append(self._offsets[-1] + p.numel())
        self._exp_avgs, self._exp_avg_sqs = self._split(self.exp_avg), self._split(self.exp_avg_sq)
        self._steps = [self.step_count] * len(self.params)  # one count: all step together

    def zero_grad(self, set_to_none: bool = True) -> None:
        """Zero the flat gradient (``set_to_none`` is accepted for torch's signature; the
        gradients stay views, they are never set to ``None``)."""
        for p, view in zip(self.params, self._views, strict=True):
            if p.grad is not view:  # a replaced gradient is dropped: it is zeroed anyway
                p.grad = view
        self.grads.zero_()

    def _restore_grads(self) -> None:
        for p, view in zip(self.params, self._views, strict=True):
            if p.grad is not view:
                if p.grad is None:
                    view.zero_()
                else:
                    view.copy_(p.grad)
                p.grad = view

    def clip_grad_norm_(self, max_norm: float) -> Tensor:
        """Scale the gradient to a global norm of at most ``max_norm``; returns the norm
        before clipping. ``torch.nn.utils.clip_grad_norm_``'s arithmetic (the norm of the
        per-tensor norms, then one scale), so bitwise its result: a run is the same run
        as with torch's optimizer, only faster."""
        self._restore_grads()
        with torch.no_grad():
            norm = torch.linalg.vector_norm(torch.stack(torch._foreach_norm(self._views)))
            self.grads.mul_(torch.clamp(max_norm / (norm + 1e-6), max=1.0))
        return norm

    def step(self) -> None:
        """One Adam step of every parameter with its (possibly clipped) gradient."""
        if any(p.data_ptr() != ptr for p, ptr in zip(self.params, self._ptrs, strict=True)):
            raise RuntimeError(
                "FlatAdam: a parameter no longer lives in the flat buffer (was the module "
                "moved with .to() after the optimizer was built?)")
        self._restore_grads()
        group = self.param_groups[0]
        beta1, beta2 = group["betas"]
        with torch.no_grad():
            self.step_count.add_(1)
            # Per-tensor views, not the flat tensors: the kernel treats each tensor's last
            # few elements (past a multiple of the vector width) in scalar code, which rounds
            # differently; on the views every element gets torch's exact arithmetic.
            torch._fused_adam_(
                self.params, self._views, self._exp_avgs, self._exp_avg_sqs, [],
                self._steps, lr=group["lr"], beta1=beta1, beta2=beta2,
                weight_decay=group["weight_decay"], eps=group["eps"], amsgrad=False,
                maximize=False, grad_scale=None, found_inf=None)

    def _split(self, flat: Tensor) -> list[Tensor]:
        return [flat[a:b].view_as(p) for p, a, b in
                zip(self.params, self._offsets[:-1], self._offsets[1:], strict=True)]

    def state_dict(self) -> dict[str, Any]:
        """torch.optim.Adam's layout: per-parameter ``step``, ``exp_avg``, ``exp_avg_sq``
        (copies), none before the first step, and the hyperparameters."""
        state: dict[int, dict[str, Tensor]] = {}
        if float(self.step_count) > 0:
            state = {i: {"step": self.step_count.clone(), "exp_avg": m.clone(),
                         "exp_avg_sq": v.clone()}
                     for i, (m, v) in enumerate(zip(self._split(self.exp_avg),
                                                    self._split(self.exp_avg_sq),
                                                    strict=True))}
        return {"state": state,
                "param_groups": [{**self.param_groups[0],
                                  "params": list(range(len(self.params)))}]}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        """Load a ``state_dict`` of this class or of ``torch.optim.Adam`` over the same
        parameters, in the same order."""
        groups, state = state_dict["param_groups"], state_dict["state"]
        n = sum(len(g["params"]) for g in groups)
        if len(groups) != 1 or n != len(self.params):
            raise ValueError(f"FlatAdam: the saved optimizer has {len(groups)} parameter "
                             f"group(s) over {n} tensors, this one 1 over {len(self.params)}")
        index = groups[0]["params"]
        saved = [state.get(k) for k in index]
        if any(s is None for s in saved) and any(s is not None for s in saved):
            raise ValueError("FlatAdam: the saved optimizer has state for only some "
                             "parameters; every parameter is stepped together here")
        steps = {float(s["step"]) for s in saved if s is not None}
        if len(steps) > 1:
            raise ValueError(f"FlatAdam: the saved parameters were stepped different numbers "
                             f"of times ({sorted(steps)}); every parameter is stepped together")
        with torch.no_grad():
            for s, m, v, p in zip(saved, self._split(self.exp_avg),
                                  self._split(self.exp_avg_sq), self.params, strict=True):
                if s is None:
                    m.zero_()
                    v.zero_()
                    continue
                if s["exp_avg"].shape != p.shape:
                    raise ValueError(f"FlatAdam: saved state of shape "
                                     f"{tuple(s['exp_avg'].shape)} for a parameter of shape "
                                     f"{tuple(p.shape)} (a different network?)")
                m.copy_(s["exp_avg"])
                v.copy_(s["exp_avg_sq"])
            self.step_count.fill_(steps.pop() if steps else 0.0)
        self.param_groups[0].update(
            {k: v for k, v in groups[0].items() if k != "params"})
        self.param_groups[0]["betas"] = tuple(self.param_groups[0]["betas"])
