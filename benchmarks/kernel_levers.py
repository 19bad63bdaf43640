"""Two layout levers of issue 18, each against the form drlzoo keeps, interleaved in one
process so the machine's load falls on both alike.

    python benchmarks/kernel_levers.py                      # both probes, 7 reps
    python benchmarks/kernel_levers.py --probes twin_critic --reps 11

- ``twin_critic``: TD3/SAC's twin Q as two separate MLPs (``nets.critics.QEnsemble``, kept)
  against one batched network whose weights are stacked ``(2, in, out)`` and applied with
  ``torch.baddbmm`` (one kernel per layer for both critics). One timed iteration is a
  critic step at HalfCheetah-v5's sizes (17 + 6 inputs, 256-256, batch 256): the target
  critics' forward without gradients and the min over the pair, the online critics'
  forward, the squared TD error of both, and its backward. The batched network starts from
  the separate one's weights, and the probe checks that both give the same Q-values and
  gradients (within fp32 rounding) before timing, so the two forms compute the same thing.
- ``channels_last``: the Nature DQN CNN (``nets.cnn.NatureCNN``) in PyTorch's default
  contiguous layout (kept) against ``torch.channels_last`` (the weights and the input
  batch), at DQN's batch of 32 4x84x84 uint8 frames: forward, the Huber loss of the chosen
  actions' values, and its backward.

Each rep times ``--iters`` iterations of one form, then of the other (the order alternating
from rep to rep), after ``--warmup`` untimed ones of each; the report gives the median ms
per iteration of each form and their ratio, the per-rep figures, the machine, its load
average and the commit, in ``benchmarks/results/kernel_levers.md``. One torch thread.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import Tensor, nn

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine
from drlzoo.nets.cnn import NatureCNN
from drlzoo.nets.critics import QEnsemble

RESULTS = Path(__file__).resolve().parent / "results"
OBS, ACT, BATCH, HIDDEN = 17, 6, 256, (256, 256)  # HalfCheetah-v5, TD3/SAC's sizes


class BatchedTwin(nn.Module):
    """The twin critics as one network: layer ``k`` holds both critics' weights as a
    ``(2, in, out)`` tensor, so ``x @ W + b`` for the pair is one ``baddbmm``."""

    def __init__(self, separate: QEnsemble) -> None:
        super().__init__()
        layers = [[m for m in q if isinstance(m, nn.Linear)] for q in separate.qs]
        self.weights = nn.ParameterList(
            nn.Parameter(torch.stack([q[k].weight.detach().t() for q in layers]).contiguous())
            for k in range(len(layers[0])))
        self.biases = nn.ParameterList(
            nn.Parameter(torch.stack([q[k].bias.detach() for q in layers]).unsqueeze(1))
            for k in range(len(layers[0])))

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        """Q-values of shape ``(2, batch)``, as ``QEnsemble.forward``."""
        x = torch.cat([obs, action], dim=-1).expand(len(self.weights[0]), -1, -1)
        last = len(self.weights) - 1
        for k, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if k < last:
                x = torch.relu(x)
        return x.squeeze(-1)


def critic_step(online: nn.Module, target: nn.Module, batch: tuple[Tensor, ...]) -> None:
    obs, act, next_obs, next_act, reward = batch
    with torch.no_grad():
        y = reward + 0.99 * target(next_obs, next_act).min(dim=0).values
    q = online(obs, act)
    loss = ((q - y) ** 2).mean(dim=1).sum()
    for p in online.parameters():
        p.grad = None
    loss.backward()


def twin_critic_forms() -> dict[str, Callable[[], None]]:
    g = torch.Generator().manual_seed(0)
    batch = (torch.randn(BATCH, OBS, generator=g), torch.rand(BATCH, ACT, generator=g) * 2 - 1,
             torch.randn(BATCH, OBS, generator=g), torch.rand(BATCH, ACT, generator=g) * 2 - 1,
             torch.randn(BATCH, generator=g))
    torch.manual_seed(0)
    separate, separate_target = QEnsemble(OBS, ACT, HIDDEN), QEnsemble(OBS, ACT, HIDDEN)
    batched, batched_target = BatchedTwin(separate), BatchedTwin(separate_target)
    for net in (separate_target, batched_target):
        net.requires_grad_(False)
    # The same function: equal Q-values and gradients before anything is timed.
    torch.testing.assert_close(batched(*batch[:2]), separate(*batch[:2]), rtol=1e-5, atol=1e-5)
    critic_step(separate, separate_target, batch)
    critic_step(batched, batched_target, batch)
    first = next(m for m in separate.qs[1] if isinstance(m, nn.Linear))
    assert first.weight.grad is not None and batched.weights[0].grad is not None
    torch.testing.assert_close(batched.weights[0].grad[1].t(), first.weight.grad,
                               rtol=1e-4, atol=1e-5)
    return {"two MLPs (QEnsemble, kept)": lambda: critic_step(separate, separate_target, batch),
            "one baddbmm network": lambda: critic_step(batched, batched_target, batch)}


def cnn_step(net: nn.Module, frames: Tensor, actions: Tensor) -> None:
    q = net(frames).gather(1, actions).squeeze(1)
    loss = F.smooth_l1_loss(q, torch.zeros_like(q))
    for p in net.parameters():
        p.grad = None
    loss.backward()


def channels_last_forms() -> dict[str, Callable[[], None]]:
    g = torch.Generator().manual_seed(0)
    frames = torch.randint(0, 256, (32, 4, 84, 84), dtype=torch.uint8, generator=g)
    actions = torch.randint(0, 6, (32, 1), generator=g)
    torch.manual_seed(0)
    default = NatureCNN(4, 6)
    last = NatureCNN(4, 6)
    last.load_state_dict(default.state_dict())
    last = last.to(memory_format=torch.channels_last)
    frames_last = frames.contiguous(memory_format=torch.channels_last)
    torch.testing.assert_close(last(frames_last), default(frames), rtol=1e-4, atol=1e-5)
    return {"contiguous (kept)": lambda: cnn_step(default, frames, actions),
            "channels_last": lambda: cnn_step(last, frames_last, actions)}


PROBES: dict[str, tuple[str, Callable[[], dict[str, Callable[[], None]]]]] = {
    "twin_critic": ("TD3/SAC twin critic step, HalfCheetah-v5 sizes (23 inputs, 256-256, "
                    "batch 256)", twin_critic_forms),
    "channels_last": ("Nature DQN CNN step, batch 32 of 4x84x84 uint8 frames, 6 actions",
                      channels_last_forms),
}


def time_forms(forms: dict[str, Callable[[], None]], reps: int, iters: int,
               warmup: int) -> dict[str, list[float]]:
    """ms per iteration of each form, one figure per rep, the forms alternating."""
    for fn in forms.values():
        for _ in range(warmup):
            fn()
    names = list(forms)
    ms: dict[str, list[float]] = {name: [] for name in names}
    for rep in range(reps):
        for name in names if rep % 2 == 0 else names[::-1]:
            t = time.perf_counter()
            for _ in range(iters):
                forms[name]()
            ms[name].append((time.perf_counter() - t) * 1000 / iters)
    return ms


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--probes", nargs="+", choices=sorted(PROBES), default=list(PROBES))
    p.add_argument("--reps", type=int, default=7)
    p.add_argument("--iters", type=int, default=100)
    p.add_argument("--warmup", type=int, default=10)
    p.add_argument("--out", type=Path, default=RESULTS / "kernel_levers.md")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    load = os.getloadavg()
    lines = ["# Layout levers: the twin critic as one bmm network, channels_last for the CNN",
             "",
             f"- Command: `python benchmarks/kernel_levers.py {' '.join(argv or sys.argv[1:])}`",
             f"- Machine: {machine()}; one torch thread; load average at the start "
             f"{load[0]:.2f} (1 min), {load[1]:.2f} (5 min)",
             f"- Commit: {git_commit()}; {time.strftime('%Y-%m-%d %H:%M')}",
             f"- Each rep: {args.iters} iterations of one form, then of the other (order "
             f"alternating), after {args.warmup} warm-up iterations of each; medians over "
             f"{args.reps} reps. The forms are checked to compute the same values first.",
             "",
             "| probe | form | ms per iteration (median) | / kept | per rep (ms) |",
             "|---|---|---|---|---|"]
    for name in args.probes:
        title, build = PROBES[name]
        ms = time_forms(build(), args.reps, args.iters, args.warmup)
        kept = statistics.median(next(iter(ms.values())))
        for form, values in ms.items():
            med = statistics.median(values)
            lines.append(f"| {title} | {form} | {med:.3f} | {med / kept:.2f}× "
                         f"| {', '.join(f'{v:.2f}' for v in values)} |")
            print(f"{name}: {form}: {med:.3f} ms ({med / kept:.2f}x)", flush=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"report: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
