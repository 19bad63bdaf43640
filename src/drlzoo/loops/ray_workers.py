"""``algo.backend=ray``: A3C's actor-learners as Ray actors, the learner an asynchronous
parameter server (Mnih et al. 2016, "Asynchronous Methods for Deep Reinforcement
Learning", Sec. 4 and Algorithm S3; the parameter server of Gorila, Nair et al. 2015, which
Sec. 4 replaced by threads of one machine and which comes back here to go past one).

Across machines no memory is shared, so Algorithm S3 is split where the gradient is: each
actor (``RayWorker``) holds its own env, seed stream, rollout store and copy theta' of the
networks, and for every call loads the weights it is sent (step 1), collects up to
``n_steps`` steps, stopping at an episode's end (step 2), computes the n-step returns or
GAE (step 3) and the gradient of A2C's loss at theta' (step 4), and returns the gradient,
flat, in one tensor, with its step count, its finished episode and its loss terms. The
learner, this process, applies each gradient as it arrives (``ray.wait`` on the outstanding
calls) with the clipped RMSprop step of ``ops.optim`` on its own parameters (step 5) and
sends that actor the current weights with its next call.

What is shared with the process backend, and why: the worker-side steps are the same
functions (``collect_with_returns`` of ``loops/asynchronous.py``, ``a2c_backward`` of
``agents/a2c.py``), and the optimizer step is ``update``'s, so the two backends differ in
where the gradient is applied, not in the maths; the loop around them (evaluation,
TensorBoard, progress, ``summary.json``, checkpoints, signals) is ``AsyncLoop``, which
drives this class as it drives ``ProcessWorkers`` (``WorkerBackend``). What differs:

- theta moves only in the learner, one gradient at a time (no Hogwild race), at weights
  as stale as the calls in flight (the process workers' gradients are as stale as their
  rollouts); the RMSprop statistics are the learner's alone, which is what "shared
  RMSProp" amounts to when one process applies every gradient.
- nothing needs parking for an evaluation or a checkpoint: theta and the counters move
  only in ``poll``, on the loop's thread, so while it evaluates they stand still, and the
  actors' gradients wait in Ray's object store. A checkpoint holds what the process
  backend's holds; calls in flight when the run stops are dropped, their steps uncounted.
- the global step count is the learner's: the steps of every applied gradient.

Faults: an actor that raises fails the run with its exception in one line (Ray hands it
back from ``ray.get``); one that dies (``RayActorError``: killed, out of memory, its node
lost) fails it with one line naming the worker. However the run ends, every actor is
killed (``ray.kill``), and a cluster this run started is shut down (``ray_cluster``); a
joined cluster is left running, without this run's actors. Ray starts its actors in process
groups of their own, so a Ctrl-C at a terminal or a SIGTERM to the run's process group
reaches the learner, which stops them, and not the actors. (A local cluster's own daemons,
raylet and GCS, are in the run's group and take the signal too; the learner needs neither
to write its checkpoint, and exits 130 or 143 as with processes.)

Ray is imported only here and only when ``algo.backend=ray`` (the ``[ray]`` extra).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import socket
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor

from drlzoo.buffers.rollout import make_rollout
from drlzoo.envs.make import make_env
from drlzoo.errors import ConfigError, DrlzooError, RunFailedError
from drlzoo.loops.asynchronous import (
    CPU,
    STOP_TIMEOUT_S,
    Episode,
    WorkerEnv,
    collect_with_returns,
    one_line,
    worker_seed,
)
from drlzoo.loops.common import check_finite
from drlzoo.ops.precision import update_autocast

if TYPE_CHECKING:
    from drlzoo.loops.asynchronous import AsyncLoop

log = logging.getLogger("drlzoo")

# ray.init retries an address where no Ray cluster answers for minutes (still waiting after
# 120 s on 127.0.0.1:1, ray 2.61); a TCP connect there fails at once or after this.
PROBE_TIMEOUT_S = 5.0
# Placing the actors can take a while on a busy or autoscaling cluster; one that cannot
# place them at all (too few CPUs) would otherwise keep the run waiting forever.
READY_TIMEOUT_S = 300.0

# What a call returns: (flat gradient, env steps, (return, length, game score) of an episode
# it ended, loss terms).
WorkResult = tuple[Tensor, int, Episode | None, dict[str, float]]


def import_ray() -> Any:
    """The ``ray`` module, or the ConfigError that says how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError('algo.backend=ray needs Ray, which is not installed: '
                          'pip install -e ".[ray]"') from None
    return ray


def _first_line(e: BaseException) -> str:
    lines = str(e).strip().splitlines()
    return lines[0] if lines else type(e).__name__


def _probe(address: str) -> None:
    """Refuse, in one line and in at most ``PROBE_TIMEOUT_S``, an address where nothing
    listens (``ray.init`` would wait there for minutes). ``auto`` is first resolved as
    ``ray.init`` resolves it (``RAY_ADDRESS``, else the cluster ``ray start`` recorded on
    this machine)."""
    target = address
    if address == "auto":
        try:
            from ray._private.services import canonicalize_bootstrap_address
        except ImportError:  # a Ray without it: ray.init finds the cluster, or says why not
            return
        try:
            target = canonicalize_bootstrap_address("auto") or ""
        except ConnectionError as e:
            raise ConfigError(f"algo.ray_address=auto: no running Ray cluster found "
                              f"({_first_line(e)})") from None
    host, sep, port = target.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")  # an IPv6 address in brackets
    if not sep or not host or not port.isdigit():
        raise ConfigError(f"algo.ray_address={address}: expected auto, host:port or "
                          "ray://host:port")
    try:
        socket.create_connection((host, int(port)), timeout=PROBE_TIMEOUT_S).close()
    except OSError as e:
        reason = e.strerror or str(e) or type(e).__name__
        raise ConfigError(
            f"algo.ray_address={address}: no Ray cluster answers at {host}:{port} ({reason}); "
            "start one there (ray start --head) or leave algo.ray_address unset for a local one"
        ) from None


@contextlib.contextmanager
def ray_cluster(algo: Any) -> Iterator[None]:
    """The Ray cluster of a run, around the whole run (``AsyncLoop.connect``):

    - Ray already initialised in this process (a caller's cluster, a Ray-launched sweep
      job): use it, and leave it as it was;
    - ``algo.ray_address``: join that cluster, and only disconnect at the end;
    - else start a local one with ``algo.workers`` CPUs, one per actor (the learner is this
      process, which Ray does not schedule), and shut it down at the end.

    A missing ``[ray]`` extra or an address that cannot be joined is a ConfigError, raised
    before the run dir is written."""
    ray = import_ray()
    if ray.is_initialized():
        log.info("a3c: Ray is already initialised in this process: using its cluster%s",
                 "" if algo.ray_address is None else " (algo.ray_address is not used)")
        yield
        return
    address = algo.ray_address
    if address is None:
        # "local", not None: with None, ray.init would join a cluster named by RAY_ADDRESS.
        ray.init(address="local", num_cpus=algo.workers, include_dashboard=False,
                 logging_level=logging.WARNING)
        log.info("a3c: started a local Ray cluster with %d CPUs", algo.workers)
    else:
        _probe(address)
        try:
            ray.init(address=address, logging_level=logging.WARNING)
        except (ConnectionError, RuntimeError, ValueError, TimeoutError) as e:
            raise ConfigError(f"algo.ray_address={address}: could not join the Ray cluster "
                              f"there: {_first_line(e)}") from None
        log.info("a3c: joined the Ray cluster at %s (%s CPUs)", address,
                 ray.cluster_resources().get("CPU", 0))
    try:
        yield
    finally:
        ray.shutdown()  # stops a local cluster; only disconnects from a joined one


class RayWorker:
    """One actor-learner of Algorithm S3 as a Ray actor (the module docstring). It holds no
    optimizer state: the learner's parameters come with every call, and its gradient goes
    back."""

    def start(self, index: int, seed: int, cfg: Any, agent_cls: Any) -> tuple[int, int]:
        """Build the env, agent and rollout store of worker ``index``, as a worker process
        does; returns (pid, torch threads). Not ``__init__``: an exception here then reaches
        the learner as itself, like one raised in ``work``."""
        # The worker process's name, so that logs and code that ask which worker they run in
        # (tests/robust/faulty_env.py) see the same on both backends.
        multiprocessing.current_process().name = f"a3c-worker-{index}"
        torch.set_num_threads(1)  # as a worker process: more would fight over the cores
        self.algo, self.precision = cfg.algo, cfg.precision
        self.env = make_env(cfg.env, seed)
        space, actions = self.env.observation_space, self.env.action_space
        self.agent = agent_cls(self.algo, space, actions, CPU, seed)
        self.rollout = make_rollout(self.algo, space, actions, CPU, seed)
        self.w = WorkerEnv(self.env, seed)
        return os.getpid(), torch.get_num_threads()

    def work(self, weights: Tensor) -> WorkResult:
        """Steps 1-4 of Algorithm S3 at ``weights``: the gradient of one rollout."""
        self.agent.load_weights(weights)
        ended = collect_with_returns(self.agent, self.w, self.rollout, self.algo)
        with update_autocast(self.precision, CPU):
            gradient, metrics = self.agent.gradient(self.rollout.get())
        return gradient, self.rollout.pos, ended, {k: float(v) for k, v in metrics.items()}


class RayWorkers:
    """The learner's side (``asynchronous.WorkerBackend``): one Ray actor per worker and at
    most one call in flight per actor. ``applied[i]``: the gradients of worker ``i`` applied
    to theta in this process."""

    def __init__(self, loop: AsyncLoop) -> None:
        self.loop = loop
        self.n = loop.cfg.algo.workers
        self.ready: dict[int, tuple[int, int]] = {}
        self.applied = [0] * self.n
        self._actors: list[Any] = []
        self._starting: dict[Any, int] = {}  # ObjectRef of a start call -> worker
        self._calls: dict[Any, int] = {}  # ObjectRef of a work call -> worker
        self._running = False

    def start(self) -> None:
        ray = self._ray = import_ray()
        cfg, s = self.loop.cfg, self.loop.state
        actor = ray.remote(num_cpus=1, max_restarts=0)(RayWorker)  # one CPU each
        self._actors = [actor.remote() for _ in range(self.n)]
        agent_cls = type(self.loop.agent)
        self._starting = {
            a.start.remote(i, worker_seed(cfg.seed, i, s.step), cfg, agent_cls): i
            for i, a in enumerate(self._actors)
        }
        self._started_at = time.monotonic()

    def go(self) -> None:
        self._running = True
        busy = set(self._calls.values())
        for i in range(self.n):
            if i in self.ready and i not in busy:
                self._call(i)

    def pause(self) -> bool:
        """Nothing to park: theta and the counters move only in ``poll``, on the loop's
        thread, which is the one that evaluates and checkpoints."""
        return True

    def stop(self, clean: bool) -> None:
        """``clean``: apply the gradients still in flight (each actor finishes its rollout,
        as a worker process does), waiting up to ``STOP_TIMEOUT_S``. Then kill every actor."""
        if not self._actors:
            return
        self._running = False
        try:
            deadline = time.monotonic() + STOP_TIMEOUT_S
            while clean and self._calls and time.monotonic() < deadline:
                self.poll(0.05)
            if clean and self._calls:
                log.warning("a3c: %d Ray call(s) still running after %g s: dropped",
                            len(self._calls), STOP_TIMEOUT_S)
        finally:
            for a in self._actors:
                with contextlib.suppress(Exception):  # one already dead, a cluster gone
                    self._ray.kill(a, no_restart=True)
            self._actors, self._starting, self._calls = [], {}, {}

    def poll(self, timeout: float) -> None:
        refs = [*self._starting, *self._calls]
        if not refs:
            time.sleep(timeout)
            return
        ray = self._ray
        done, _ = ray.wait(refs, num_returns=1, timeout=timeout)
        if done:  # every one that is there, not just the first
            done, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
        for ref in done:
            if ref in self._starting:
                i = self._starting.pop(ref)
                self.ready[i] = self._get(ref, i)
            else:
                i = self._calls.pop(ref)
                self._apply(i, self._get(ref, i))
                if self._running:
                    self._call(i)
        if self._starting and time.monotonic() - self._started_at > READY_TIMEOUT_S:
            cpus = ray.cluster_resources().get("CPU", 0)
            raise RunFailedError(
                f"a3c: {len(self._starting)} of {self.n} Ray actors did not start within "
                f"{READY_TIMEOUT_S:g} s (each needs 1 CPU; the cluster has {cpus:g})"
            )

    def _call(self, i: int) -> None:
        """Send worker ``i`` the current theta for its next rollout, unless the run is done
        (it stops there, as a worker process does)."""
        if self.loop.state.step < self.loop.cfg.total_steps:
            # Serialised now: later steps of theta do not change what this call computes at.
            self._calls[self._actors[i].work.remote(self.loop.agent.weights())] = i

    def _apply(self, i: int, result: WorkResult) -> None:
        """Step 5 of Algorithm S3 for one arriving gradient, and its bookkeeping: the steps
        are counted once the gradient is applied, as by a worker process."""
        gradient, steps, ended, terms = result
        loop, s = self.loop, self.loop.state
        grad_norm = loop.agent.apply_gradient(gradient)
        s.step += steps
        s.updates += 1
        self.applied[i] += 1
        metrics = {**{k: torch.tensor(v) for k, v in terms.items()}, "grad_norm": grad_norm}
        check_finite(metrics, s.step, s.updates)
        loop.metrics.add(metrics)
        if ended is not None:
            loop.record_episode(s.step, *ended)

    def _get(self, ref: Any, i: int) -> Any:
        """``ray.get``, with a worker's failure as one line naming it."""
        exceptions = self._ray.exceptions
        try:
            return self._ray.get(ref)
        except exceptions.RayTaskError as e:  # the actor raised: Ray hands back its exception
            cause = e.cause if isinstance(e.cause, BaseException) else e
            if not isinstance(cause, DrlzooError):  # the traceback for the log
                log.error("a3c worker %d raised:\n%s", i, str(e).rstrip())
            raise RunFailedError(f"a3c worker {i} failed: {one_line(cause)}") from None
        except exceptions.RayActorError as e:  # it died: killed, out of memory, node lost
            pid = f" (pid {self.ready[i][0]})" if i in self.ready else ""
            raise RunFailedError(f"a3c worker {i}{pid} died: {_first_line(e)}") from None
        except exceptions.RayError as e:
            raise RunFailedError(f"a3c worker {i} failed: {type(e).__name__}: "
                                 f"{_first_line(e)}") from None
