"""``python -m drlzoo.export run=<run dir> format=onnx|torchscript [checkpoint=best|last|<path.pt>]
[out=<file>] [overwrite=true]``: write the deterministic policy of a trained run as one
standalone file, an ONNX model or a TorchScript module, that needs neither drlzoo nor the
run dir to act.

The exported graph computes exactly what ``drlzoo.load(run, checkpoint).predict(obs,
deterministic=True)`` computes for a batch:

- **input** ``obs``: a batch ``(B, *observation_shape)`` of raw observations of
  ``policy.env()`` (the run's evaluation env with its observation wrappers: frame stacks,
  masks, Atari preprocessing live in the env, not in the graph), in the observation space's
  own dtype; ``B`` is dynamic. Atari frames go in as uint8, as the env gives them (the
  graph scales them by 1/255); other observations are cast to float32 inside the graph.
- **in the graph**: the run's observation normalisation, if it used ``algo.normalize_obs``
  (``clip((obs - mean) / sqrt(var + 1e-8), -10, 10)`` with the checkpoint's frozen running
  statistics as constants), then the deterministic policy of its family
  (``EXPORTERS``):

  - DQN, Double, Dueling, PER DQN: ``argmax_a Q(s, a)``, the greedy action;
  - DDPG, TD3: the deterministic actor ``mu(s) = tanh(MLP(s))``;
  - SAC: ``tanh(mean(s))``, the squashed Gaussian's deterministic action;
  - NAF: ``mu(s)``, the maximiser of its quadratic Q;
  - A2C, A3C, TRPO: the mode of the policy: the categorical policy's most probable action,
    the Gaussian policy's mean.

  A continuous action is then clipped to [-1, 1] and rescaled from the policies' [-1, 1]
  (docs/architecture.md, principle 6) to the env's own bounds, ``low + (a + 1) (high -
  low) / 2`` in gymnasium's float32 arithmetic, and clipped to those bounds.
- **output** ``action``: ``(B, *action_shape)`` in the action space's dtype (float32 for
  the usual Box), or ``(B,)`` int64 action indices for a Discrete space.

DRQN is refused: its action depends on the recurrent (LSTM/GRU) state that ``predict``
carries from step to step, which a stateless ``obs -> action`` graph cannot hold.

Arguments are ``key=value`` like ``drlzoo.evaluate``'s: ``run`` (required), ``format``
(required: ``onnx`` or ``torchscript``), ``checkpoint`` (``last``, the default, ``best`` or
the path of a ``.pt`` file), ``out`` (default ``<run>/export/policy.onnx`` or
``<run>/export/policy.pt``), ``overwrite`` (false: an existing ``out`` is refused),
``imports`` (the modules that register the run's env, if its config names any). The file is
written to a temporary file beside ``out`` and renamed over it, so no half-written file is
ever left. ``format=onnx`` needs the ``export`` extra (``onnx`` and ``onnxscript``, for
``torch.onnx.export(..., dynamo=True)``); running the file needs ``onnxruntime``. These are
imported only when an ONNX export is asked for.

Bad input is one ``drlzoo: error:`` line and exit status 2, as for the other commands.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers.utils import rescale_box
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.agents.ddpg import DDPG
from drlzoo.agents.dqn import DQN
from drlzoo.agents.drqn import DRQN
from drlzoo.agents.naf import NAF
from drlzoo.agents.onpolicy_common import RolloutActor
from drlzoo.agents.sac import SAC
from drlzoo.agents.td3 import TD3
from drlzoo.cli import parse_key_values
from drlzoo.errors import DrlzooError
from drlzoo.nets.actors import SquashedGaussianActor, StateDependentSquashedActor
from drlzoo.nets.naf import NAFNetwork
from drlzoo.nets.policies import CategoricalPolicy
from drlzoo.nets.policies import Policy as PolicyHead
from drlzoo.policy import Policy, checkpoint_file
from drlzoo.registry import ALGOS

# format -> the default file name under <run>/export/.
FORMATS = {"onnx": "policy.onnx", "torchscript": "policy.pt"}
EXPORT_DIR = "export"
INPUT_NAME, OUTPUT_NAME = "obs", "action"
EXAMPLE_BATCH = 3  # the traced batch: above 1, so that no exporter specialises B to 1
SELF_CHECK_ATOL = 1e-5  # the graph vs. predict, before anything is written


@dataclass
class ExportConfig:
    run: str = MISSING
    format: str = MISSING  # onnx | torchscript
    checkpoint: str = "last"  # last | best | the path of a .pt file
    out: str | None = None  # default: <run>/export/policy.onnx or policy.pt
    overwrite: bool = False  # replace an existing ``out``
    # Modules that register the run's env (see drlzoo.evaluate): never imported because a
    # checkpoint names them.
    imports: list[str] | None = None


# -- the deterministic policy of each family, in the agents' [-1, 1] or as an index ---------

def _normalizer(agent: Any) -> nn.Module:
    """The agent's frozen observation normalisation (``algo.normalize_obs``), or identity."""
    norm = getattr(agent, "obs_norm", None)
    return nn.Identity() if norm is None else norm


class GreedyQ(nn.Module):
    """DQN family: ``argmax_a Q(normalise(s), a)``."""

    def __init__(self, q: nn.Module, normalize: nn.Module) -> None:
        super().__init__()
        self.q, self.normalize = q, normalize

    def forward(self, obs: Tensor) -> Tensor:
        return self.q(self.normalize(obs)).argmax(dim=-1)


class ActorMean(nn.Module):
    """DDPG and TD3: the deterministic actor ``mu(s) = tanh(MLP(s))``."""

    def __init__(self, actor: nn.Module) -> None:
        super().__init__()
        self.actor = actor

    def forward(self, obs: Tensor) -> Tensor:
        out: Tensor = self.actor(obs)
        return out


class SquashedMean(nn.Module):
    """SAC: ``tanh(mean(s))``, what its actor returns with ``deterministic=True`` (its
    ``greedy``; with gSDE the mean is clipped to [-2, 2] first)."""

    def __init__(self, actor: SquashedGaussianActor | StateDependentSquashedActor) -> None:
        super().__init__()
        self.actor = actor

    def forward(self, obs: Tensor) -> Tensor:
        return self.actor.greedy(obs)


class NAFMu(nn.Module):
    """NAF: ``mu(s)``, the action that maximises its quadratic ``Q(s, .)``."""

    def __init__(self, q: NAFNetwork) -> None:
        super().__init__()
        self.q = q

    def forward(self, obs: Tensor) -> Tensor:
        return self.q.mu(obs)


class PolicyMode(nn.Module):
    """A2C, A3C, TRPO: the mode of ``pi(.|normalise(s))``: the most probable action of a
    categorical policy (the argmax of its softmax), the mean of a Gaussian one (gSDE's too)."""

    def __init__(self, policy: PolicyHead,
                 normalize: nn.Module) -> None:
        super().__init__()
        self.normalize = normalize
        self.categorical = isinstance(policy, CategoricalPolicy)
        self.net: nn.Module = (policy.logits if isinstance(policy, CategoricalPolicy)
                               else policy.mean)

    def forward(self, obs: Tensor) -> Tensor:
        out: Tensor = self.net(self.normalize(obs))
        return torch.softmax(out, dim=-1).argmax(dim=-1) if self.categorical else out


def _dqn(agent: Any) -> nn.Module:
    return GreedyQ(agent.q, _normalizer(agent))


def _policy_mode(agent: Any) -> nn.Module:
    return PolicyMode(agent.policy, _normalizer(agent))


# Agent class -> its deterministic policy as a module (matched with isinstance, in order).
EXPORTERS: list[tuple[type, Callable[[Any], nn.Module]]] = [
    (DQN, _dqn),
    (DDPG, lambda agent: ActorMean(agent.actor)),
    (TD3, lambda agent: ActorMean(agent.actor)),
    (SAC, lambda agent: SquashedMean(agent.actor)),
    (NAF, lambda agent: NAFMu(agent.q)),
    (RolloutActor, _policy_mode),
]
REFUSED: dict[type, str] = {
    DRQN: "it is recurrent: its action depends on the LSTM/GRU state that predict carries "
          "from step to step, which a stateless obs -> action graph cannot hold",
}


def exportable_algos() -> list[str]:
    """The registered algorithms whose agents ``EXPORTERS`` covers."""
    covered = tuple(cls for cls, _ in EXPORTERS)
    return sorted(name for name, spec in ALGOS.items()
                  if isinstance(spec.agent, type) and not issubclass(spec.agent, tuple(REFUSED))
                  and issubclass(spec.agent, covered))


def _core(policy: Policy) -> nn.Module:
    agent, algo = policy.agent, policy.config.algo.name
    for cls, why in REFUSED.items():
        if isinstance(agent, cls):
            raise DrlzooError(f"algo={algo} cannot be exported: {why}; exportable algos: "
                              f"{', '.join(exportable_algos())}")
    for cls, build in EXPORTERS:
        if isinstance(agent, cls):
            return build(agent)
    raise DrlzooError(f"algo={algo} ({type(agent).__name__}) has no exporter; exportable "
                      f"algos: {', '.join(exportable_algos())}")


def _unit_map(space: gym.spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """``(intercept, gradient)`` of gymnasium's map of ``space`` onto [-1, 1]
    (``rescale_box``, as ``make_env`` and ``Policy.predict`` use it): ``predict`` maps an
    action back with ``(a - intercept) / gradient``; the graph does the same with the same
    float32 constants, so it rounds as ``predict`` does. Taken from gymnasium's own map
    where it exposes them, else computed as gymnasium computes them."""
    ones = np.ones(space.shape, dtype=np.float32)
    _, _, to_env = rescale_box(space, -ones, ones)
    names = to_env.__code__.co_freevars
    cells = dict(zip(names, (c.cell_contents for c in to_env.__closure__ or ()), strict=False))
    if isinstance(cells.get("intercept"), np.ndarray) and isinstance(cells.get("gradient"),
                                                                       np.ndarray):
        return cells["intercept"], cells["gradient"]
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    finite_low, finite_high = np.isfinite(low), np.isfinite(high)
    both = finite_low & finite_high
    gradient = np.ones(space.shape, dtype=space.dtype)
    gradient[both] = 2.0 / (high[both] - low[both])
    intercept = np.zeros(space.shape, dtype=space.dtype)
    intercept[finite_high] = 1.0 - space.high[finite_high]
    intercept[finite_low] = gradient[finite_low] * -space.low[finite_low] - 1.0
    return intercept, gradient


class ExportedPolicy(nn.Module):
    """``obs -> action`` as ``Policy.predict(obs, deterministic=True)`` for a batch (see the
    module docstring): float32 cast (uint8 frames kept), the family's deterministic policy
    (with the observation normalisation), then, for a Box, clip to [-1, 1], rescale to the
    env's bounds and clip to them, in the Box's dtype; for a Discrete space, int64."""

    low: Tensor
    high: Tensor
    intercept: Tensor
    gradient: Tensor

    def __init__(self, core: nn.Module, action_space: gym.Space) -> None:
        super().__init__()
        self.core = core
        self.box = isinstance(action_space, gym.spaces.Box)
        self.out_dtype = torch.int64
        if isinstance(action_space, gym.spaces.Box):
            intercept, gradient = _unit_map(action_space)
            self.register_buffer("intercept", torch.as_tensor(intercept))
            self.register_buffer("gradient", torch.as_tensor(gradient))
            self.register_buffer("low", torch.as_tensor(action_space.low))
            self.register_buffer("high", torch.as_tensor(action_space.high))
            self.out_dtype = torch.from_numpy(np.zeros(0, dtype=action_space.dtype)).dtype

    def forward(self, obs: Tensor) -> Tensor:
        x = obs if obs.dtype == torch.uint8 else obs.float()
        action = self.core(x)
        if not self.box:
            return action.to(torch.int64)
        action = action.clamp(-1.0, 1.0)
        action = (action - self.intercept) / self.gradient
        action = torch.minimum(torch.maximum(action, self.low), self.high)
        return action.to(self.out_dtype)


def policy_module(policy: Policy) -> ExportedPolicy:
    """The deterministic policy of a loaded ``Policy`` as one ``nn.Module`` (``obs ->
    action``, batched), on the CPU, in eval mode, without gradients."""
    module = ExportedPolicy(_core(policy), policy.action_space).cpu().eval()
    for p in module.parameters():
        p.requires_grad_(False)
    return module


# -- writing the file -----------------------------------------------------------------------

def _example(policy: Policy, batch: int = EXAMPLE_BATCH, seed: int = 0) -> Tensor:
    """A batch of observations from the observation space (seeded), for tracing and for the
    self-check: finite values even where the space is unbounded."""
    space = policy.observation_space
    assert isinstance(space, gym.spaces.Box), type(space)
    space.seed(seed)
    obs = np.stack([space.sample() for _ in range(batch)])
    return torch.as_tensor(obs)


def _self_check(module: nn.Module, policy: Policy, obs: Tensor) -> None:
    """The module must answer as ``predict`` does before it is written (a change to an
    agent's ``act`` that the exporter does not follow is caught here)."""
    with torch.no_grad():
        got = module(obs).numpy()
    policy.reset()
    want = np.asarray(policy.predict(obs.numpy(), deterministic=True))
    if got.shape != want.shape or not np.allclose(got, want, rtol=0, atol=SELF_CHECK_ATOL):
        raise RuntimeError(f"the exported policy of {policy.config.algo.name} does not match "
                           f"Policy.predict (max |diff| "
                           f"{np.abs(got.astype(np.float64) - want).max():.3g})")


def _metadata(policy: Policy) -> dict[str, str]:
    """What the file says about itself: the run, the checkpoint, the input and output."""
    obs_space, act_space = policy.observation_space, policy.action_space
    action = (f"int64 (B,) index in Discrete({act_space.n})"
              if isinstance(act_space, gym.spaces.Discrete)
              else f"{act_space.dtype} (B, {', '.join(map(str, act_space.shape or ()))}) in "
                   f"[{act_space.low.tolist()}, {act_space.high.tolist()}]"
              if isinstance(act_space, gym.spaces.Box) else str(act_space))
    return {
        "drlzoo.algo": policy.config.algo.name,
        "drlzoo.env": policy.config.env.id,
        "drlzoo.checkpoint": str(policy.checkpoint),
        "drlzoo.step": str(policy.step),
        "drlzoo.input": f"{INPUT_NAME}: {obs_space.dtype} (B, "
                        f"{', '.join(map(str, obs_space.shape or ()))}), raw observations "
                        "of policy.env()",
        "drlzoo.output": f"{OUTPUT_NAME}: {action}, deterministic",
    }


def _check_onnx_dependencies() -> None:
    import importlib

    for name in ("onnx", "onnxscript"):
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise DrlzooError(f"format=onnx needs onnx and onnxscript ({e}): pip install "
                              "'drlzoo[export]' (or: pip install onnx onnxscript "
                              "onnxruntime)") from None


@contextlib.contextmanager
def _quiet_logger(name: str) -> Iterator[None]:
    """Only errors from logger ``name`` (and its children) while the block runs."""
    logger = logging.getLogger(name)
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def _write_onnx(module: nn.Module, example: Tensor, path: Path, meta: dict[str, str]) -> None:
    """``torch.onnx.export(..., dynamo=True)`` (torch.export, then the ONNX translation),
    with a dynamic batch dimension and the weights inside the file."""
    batch = torch.export.Dim("batch", min=1)
    quiet = io.StringIO()  # the exporter reports its steps on stdout
    try:
        with contextlib.redirect_stdout(quiet), warnings.catch_warnings(), _quiet_logger(
                "torch.onnx"):  # e.g. "torchvision is not installed. Skipping ..."
            warnings.simplefilter("ignore")
            program = torch.onnx.export(
                module, (example,), input_names=[INPUT_NAME], output_names=[OUTPUT_NAME],
                dynamic_shapes={"obs": {0: batch}}, dynamo=True, external_data=False,
                verbose=False)
    except Exception as e:
        first = (str(e).splitlines() or [""])[0]
        raise RuntimeError(f"torch.onnx.export failed: {type(e).__name__}: {first}") from e
    assert program is not None
    program.model.metadata_props.update(meta)
    with contextlib.redirect_stdout(quiet):
        program.save(str(path), external_data=False)


def _write_torchscript(module: nn.Module, example: Tensor, path: Path,
                       meta: dict[str, str]) -> None:
    """``torch.jit.trace`` of the module on an example batch (no branch depends on the
    batch size, so the trace takes any ``B``), saved with ``meta`` as ``drlzoo.json``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch.jit's deprecation notice
        traced = torch.jit.trace(module, (example,), check_trace=True)
        torch.jit.save(traced, str(path),
                       _extra_files={"drlzoo.json": json.dumps(meta, indent=1)})


WRITERS = {"onnx": _write_onnx, "torchscript": _write_torchscript}


def _output_path(run: Path, format: str, out: str | os.PathLike[str] | None,
                 overwrite: bool) -> Path:
    path = run / EXPORT_DIR / FORMATS[format] if out is None else Path(out)
    if path.is_dir():
        raise DrlzooError(f"out={path} is a directory; name the file to write")
    if path.exists() and not overwrite:
        raise DrlzooError(f"out={path} exists; pass overwrite=true to replace it, or another "
                          "out=<file>")
    return path


def export(run: str | os.PathLike[str], format: str, checkpoint: str | os.PathLike[str] = "last",
           out: str | os.PathLike[str] | None = None, *, overwrite: bool = False,
           imports: list[str] | None = None) -> Path:
    """Write the deterministic policy of ``run``'s ``checkpoint`` as ``format`` (``onnx``
    or ``torchscript``) to ``out`` (default ``<run>/export/policy.onnx`` or ``policy.pt``)
    and return its path. The graph (see the module docstring): raw observations ``(B,
    *obs_shape)`` in, the observation normalisation and the family's deterministic policy,
    then the env's own actions out (a Box: rescaled to its bounds; Discrete: int64
    indices), as ``drlzoo.load(run, checkpoint).predict(obs)``. An existing ``out`` is
    refused unless ``overwrite``; the file appears whole or not at all. Bad input is one
    ``DrlzooError``."""
    if format not in FORMATS:
        raise DrlzooError(f"format={format!r} is not an export format; valid: "
                          f"{', '.join(FORMATS)}")
    run_dir = Path(run)
    if not run_dir.is_dir():
        raise DrlzooError(f"run dir {run_dir} does not exist" if not run_dir.exists()
                          else f"run dir {run_dir} is a file, not a run dir")
    ckpt = checkpoint_file(run_dir, checkpoint)
    if not ckpt.is_file():
        raise DrlzooError(f"checkpoint file {ckpt} does not exist; valid: last, best, or "
                          "the path of a .pt file")
    path = _output_path(run_dir, format, out, overwrite)
    if format == "onnx":
        _check_onnx_dependencies()
    policy = Policy.from_file(ckpt, device="cpu", imports=imports,
                              how="add imports=[...] to the command")
    if not isinstance(policy.observation_space, gym.spaces.Box):
        raise DrlzooError(f"observation space {policy.observation_space} cannot be exported: "
                          "only Box observations are")
    module = policy_module(policy)
    example = _example(policy)
    _self_check(module, policy, example)
    meta = _metadata(policy)

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        WRITERS[format](module, example, tmp, meta)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        if path.exists() and not overwrite:  # appeared while exporting
            raise DrlzooError(f"out={path} exists; pass overwrite=true to replace it")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


# -- the command line -----------------------------------------------------------------------

def parse_args(argv: list[str]) -> ExportConfig:
    if any(a.startswith("run=") for a in argv) and not any(a.startswith("format=") for a in argv):
        raise DrlzooError(f"format=... is required; valid: {', '.join(FORMATS)}")
    cfg = parse_key_values(ExportConfig, argv, "drlzoo.export", __doc__)
    if cfg.format not in FORMATS:
        raise DrlzooError(f"format={cfg.format!r} is not an export format; valid: "
                          f"{', '.join(FORMATS)}")
    return cfg


def main(argv: list[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        path = export(args.run, args.format, args.checkpoint, args.out,
                      overwrite=args.overwrite, imports=args.imports)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"exported: {path} ({args.format}, deterministic policy of {args.run}, "
          f"checkpoint={args.checkpoint})")


if __name__ == "__main__":
    main()
