"""The asynchronous loop: A3C's actor-learners as Hogwild worker processes on one machine
(Mnih et al. 2016, "Asynchronous Methods for Deep Reinforcement Learning", Sec. 4 and
Algorithm S3; Recht et al. 2011, "Hogwild!"), or as Ray actors whose gradients a learner
applies (``algo.backend=ray``, ``loops/ray_workers.py``).

Backends. ``AsyncLoop`` is the same for both: evaluation, logging, checkpoints, signals and
when to pause. Where the workers run and how their updates reach theta is a
``WorkerBackend``: ``ProcessWorkers`` here (what the rest of this docstring describes), or
``ray_workers.RayWorkers``. Both run the same worker-side steps (``collect_with_returns``
and A2C's loss), so they differ in where a gradient is applied, not in the maths.

Workers. ``algo.workers`` processes, started with the spawn method: nothing is inherited
by fork, which keeps it CUDA-safe and copies no lock that a thread of the main process
holds. Each runs one torch thread (more would fight over the cores the workers already
share, serialising them) and has its own env, seeded by ``worker_seed``, and its own rollout
store (``make_rollout``, the storage the registry names). Each repeats Algorithm S3 through
its agent (``protocols.HogwildAgent``): ``sync`` theta' <- theta; a rollout of up to
``n_steps`` steps that stops at an episode's end (``collect``); n-step returns
(GAE(lambda) with ``gae_lambda < 1``); ``update``: the gradient at theta', one step of
theta.

What is shared:
- theta, the RMSProp statistics and step count, and the observation statistics: tensors in
  shared memory that the main process's agent makes once (``share_memory_``), before any
  worker starts; spawn hands them to each worker as handles to the same memory. Nobody
  locks them (Hogwild).
- the progress counters: per worker [env steps, updates, parked], in one shared array. A
  worker adds its rollout's steps once its update is applied; their sum (plus the steps of
  the run before a resume) is the global env-step count that drives ``total_steps`` (every
  worker stops there), ``eval.every`` and ``checkpoint.every``.
- control: [stop, running], set by the main process. With ``running`` cleared, every
  worker parks after its current update.
- messages, one pipe per worker to the main process: ready (pid, torch threads), each
  finished episode (global step, return, length), metric means about every ``log.every``
  steps, an error.

No lock, condition or shared queue is involved: every slot and every pipe has one writer.
A worker killed at any moment (SIGKILL) therefore leaves no lock held and no condition
half-notified (multiprocessing's ``Event`` and ``Condition`` would then hang the main
process), and a message is one write to a pipe, which a kill cannot cut in half.

The main process owns evaluation, TensorBoard (the on-policy loop's tags), the progress
bar, ``summary.json`` and checkpoints. For an evaluation or a checkpoint it parks the
workers, so both see one theta at one step count, and then lets them go on. A checkpoint
holds theta, the shared statistics and the counters; a resumed run continues from them with
fresh episodes and new worker seeds. It cannot repeat the run bit for bit, as the other
loops do (docs/architecture.md, principle 7): the order in which the workers' updates land
is up to the OS scheduler.

Signals and faults. Workers ignore SIGINT, SIGTERM and SIGUSR1 (a Ctrl-C, or a cluster's
SIGTERM, reaches the whole process group): the main process handles them (``RunControl``)
and stops the workers, and the lifecycle checkpoints and exits 130 or 143. A worker that
raises sends its error and exits 1; one that dies without a word (SIGKILL, the OOM killer)
is found by its exit code. Either fails the run with one line naming the worker. However
the run ends, every worker is stopped (``stop``, a join with a timeout, then SIGKILL), and a
worker whose parent died exits by itself: none is left running, nothing waits forever.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing import connection as mp_connection
from multiprocessing.connection import Connection
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch
import torch.multiprocessing as mp
from torch import Tensor

from drlzoo.buffers.rollout import RolloutBuffer, make_rollout
from drlzoo.envs.make import make_env
from drlzoo.errors import DrlzooError, NonFiniteError, RunFailedError
from drlzoo.loops.common import LoopBase, LoopState, MetricMeans, check_finite
from drlzoo.loops.evaluation import obs_tensor
from drlzoo.loops.on_policy import crossed
from drlzoo.ops.precision import update_autocast
from drlzoo.protocols import AsyncAgent, HogwildAgent, OnPolicyAgent
from drlzoo.runs.control import CHECKPOINT_SIGNAL, STOP_SIGNALS, RunControl
from drlzoo.runs.logger import RunLogger

log = logging.getLogger("drlzoo")

CPU = torch.device("cpu")
WORKER_SIGNALS = {*STOP_SIGNALS, CHECKPOINT_SIGNAL}  # the main process's to handle
STOP_TIMEOUT_S = 10.0  # a stopped worker finishes its rollout in milliseconds
# A message must stay one write to the pipe (at most PIPE_BUF = 4096 bytes): a worker killed
# in the middle of a longer one would leave half a message for the main process to wait on.
MAX_TEXT = 2500


def worker_seed(seed: int, worker: int, start_step: int) -> int:
    """The seed of worker ``worker``'s env, spaces and action sampling, drawn from (run seed,
    worker, the step this process started from): the workers differ from each other, from
    the evaluation env (``seed + 10_000``) and from the workers before a resume."""
    entropy = [seed % 2**63, worker, start_step]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0])


class WorkerEnv:
    """One worker's env, its current observation and the running episode's return and
    length."""

    def __init__(self, env: gym.Env, seed: int) -> None:
        self.env = env
        self.obs, _ = env.reset(seed=seed)
        self.ret, self.length = 0.0, 0
        # Box actions are sampled from an unbounded Gaussian: clip to the env's [-1, 1].
        self.clip = isinstance(env.action_space, gym.spaces.Box)


Episode = tuple[float, int, float | None]  # (return, length, Atari game score if a game ended)


def collect(agent: OnPolicyAgent, w: WorkerEnv, rollout: RolloutBuffer, n_steps: int
            ) -> tuple[Tensor, Episode | None]:
    """Algorithm S3's inner loop into ``rollout`` (one env): act for ``n_steps`` steps or
    until the episode ends, then value the stored observations and the one after the last
    step in one batch. Returns V(observation after the last step) and, if the rollout ended
    an episode, its (return, length, game score): the score is an Atari game's raw score
    when the episode (a life) ended the game, else None. The env is then reset for the next
    rollout."""
    rollout.reset(fresh_episodes=True)
    ended = None
    for _ in range(n_steps):
        action, log_prob, obs_t = agent.step(obs_tensor(w.obs, CPU))  # obs_t: as acted on
        env_action = action[0].numpy()
        if w.clip:
            env_action = np.clip(env_action, -1.0, 1.0)
        next_obs, r, terminated, truncated, info = w.env.step(env_action)
        reward = float(r)
        # A time limit bootstraps from the true final observation (principle 1); the
        # observation after this step is that one, but the store wants the value now.
        final = agent.values(obs_tensor(next_obs, CPU)) if truncated else None
        rollout.add(obs_t, action, log_prob, reward, None, terminated, truncated, final)
        w.ret += reward
        w.length += 1
        w.obs = next_obs
        if terminated or truncated:
            game = info.get("game")  # envs/atari.py's whole-game statistics
            ended = (w.ret, w.length, None if game is None else float(game["r"]))
            break
    values = agent.values(torch.cat([rollout.stored_obs(),
                                     agent.normalize(obs_tensor(w.obs, CPU))]), normalized=True)
    rollout.set_values(values[:-1])
    if ended is not None:
        w.obs, _ = w.env.reset()
        w.ret, w.length = 0.0, 0
    return values[-1:], ended


def collect_with_returns(agent: OnPolicyAgent, w: WorkerEnv, rollout: RolloutBuffer, algo: Any
                         ) -> Episode | None:
    """Algorithm S3's steps 2 and 3 as every worker runs them, a process or a Ray actor:
    ``collect``, then the n-step returns and advantages (GAE(lambda) with ``gae_lambda <
    1``) in ``rollout``. Returns the ended episode's (return, length, game score), if any."""
    last_value, ended = collect(agent, w, rollout, algo.n_steps)
    rollout.compute_returns_and_advantages(last_value, algo.gamma, algo.gae_lambda)
    return ended


# Slots of the shared arrays; each has one writer, so nothing needs a lock (module docstring).
STOP, RUNNING = 0, 1  # control: written by the main process only
STEPS, UPDATES, PARKED = 0, 1, 2  # progress[3 * worker + slot]: written by that worker only
PARK_POLL_S = 0.002


@dataclass
class _Shared:
    """What every worker gets at spawn: the config, how to build its agent, the agent's
    shared state, and the control and progress arrays."""

    cfg: Any  # the TrainConfig
    agent_cls: Callable[..., HogwildAgent]
    agent_state: dict[str, Any]  # agent.share_memory_()
    control: Any  # RawArray("b", 2): [stop, running]
    progress: Any  # RawArray("q", 3 * workers): [env steps, updates, parked] per worker
    base: tuple[int, int]  # (env steps, updates) done before this process started
    parent: int  # the main process's pid

    def global_steps(self) -> tuple[int, int]:
        """(env steps, updates) of the run so far, every worker's included."""
        p = self.progress
        return self.base[0] + sum(p[STEPS::3]), self.base[1] + sum(p[UPDATES::3])

    def parent_alive(self) -> bool:
        return os.getppid() == self.parent


def one_line(e: BaseException) -> str:
    """The last line of a traceback, ``Type: message`` (a drlzoo error: its message), cut to
    its first line."""
    text = str(e).strip()
    if not isinstance(e, DrlzooError):
        text = f"{type(e).__name__}: {text}" if text else type(e).__name__
    return text.splitlines()[0][:MAX_TEXT] if text else type(e).__name__


def _worker_main(index: int, seed: int, sh: _Shared, conn: Connection) -> None:
    """A worker process's entry point (spawn). ``conn``: its own pipe to the main process
    (one writer, no lock; a message is one atomic write)."""
    for s in WORKER_SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, WORKER_SIGNALS)  # blocked by the parent
    torch.set_num_threads(1)
    try:
        _work(index, seed, sh, conn)
    except Exception as e:
        # The full traceback for the log, unless it is one of drlzoo's explained errors.
        tb = None if isinstance(e, DrlzooError) else traceback.format_exc()[-MAX_TEXT:]
        with contextlib.suppress(OSError):  # a main process that is gone reads nothing
            conn.send(("error", index, type(e).__name__, one_line(e), tb))
        raise SystemExit(1) from None  # exit status 1, without a second traceback
    finally:
        conn.close()


def _park(sh: _Shared, mine: int) -> None:
    """Wait while the main process evaluates or checkpoints (``running`` cleared)."""
    sh.progress[mine + PARKED] = 1
    try:
        while not sh.control[RUNNING] and not sh.control[STOP] and sh.parent_alive():
            time.sleep(PARK_POLL_S)
    finally:
        sh.progress[mine + PARKED] = 0


def _work(index: int, seed: int, sh: _Shared, conn: Connection) -> None:
    cfg, algo = sh.cfg, sh.cfg.algo
    env = make_env(cfg.env, seed)
    try:
        agent = sh.agent_cls(algo, env.observation_space, env.action_space, CPU, seed)
        agent.attach(sh.agent_state)
        rollout = make_rollout(algo, env.observation_space, env.action_space, CPU, seed)
        w = WorkerEnv(env, seed)
        conn.send(("ready", index, os.getpid(), torch.get_num_threads()))
        mine, progress = 3 * index, sh.progress
        metrics, since_flush = MetricMeans(), 0
        flush_every = max(1, cfg.log.every // algo.workers)  # ~ one message per log.every
        while not sh.control[STOP] and sh.parent_alive():
            if not sh.control[RUNNING]:
                _park(sh, mine)
                continue
            agent.sync()
            ended = collect_with_returns(agent, w, rollout, algo)
            with update_autocast(cfg.precision, CPU):
                update_metrics = agent.update(rollout.get())
            progress[mine + STEPS] += rollout.pos  # counted once applied (module docstring)
            progress[mine + UPDATES] += 1
            step, updates = sh.global_steps()
            check_finite(update_metrics, step, updates)
            metrics.add(update_metrics)
            since_flush += rollout.pos
            if ended is not None:
                conn.send(("episode", index, step, *ended))
            if since_flush >= flush_every:
                conn.send(("metrics", index, metrics.pop()))
                since_flush = 0
            if step >= cfg.total_steps:
                break
        if metrics.counts and sh.parent_alive():
            conn.send(("metrics", index, metrics.pop()))
    finally:
        env.close()


class WorkerBackend(Protocol):
    """Where the asynchronous loop's actor-learners run and how their updates reach theta:
    ``ProcessWorkers`` (Hogwild processes on this machine, below) or
    ``ray_workers.RayWorkers`` (Ray actors and a parameter server, ``algo.backend=ray``).
    Everything else, evaluation, TensorBoard, progress, ``summary.json``, checkpoints,
    signals and when to pause, is ``AsyncLoop``'s, the same for both.

    The loop calls ``start`` once; ``poll`` until every worker is in ``ready``; ``go``;
    then ``poll`` over and over, ``pause`` and ``go`` around each evaluation and
    checkpoint, and ``stop`` however the run ends."""

    ready: dict[int, tuple[int, int]]  # worker -> (pid, torch threads), as it reported

    def start(self) -> None:
        """Start every worker (a worker does no update before the first ``go``)."""
        ...

    def poll(self, timeout: float) -> None:
        """Take what the workers sent, waiting up to ``timeout`` s for the first of it:
        record their episodes and metrics on the loop, bring ``loop.state.step`` and
        ``updates`` up to date, and raise ``RunFailedError`` for a worker that failed."""
        ...

    def go(self) -> None:
        """Let the workers update theta (again)."""
        ...

    def pause(self) -> bool:
        """Stop theta and the counters from moving; False if a stop signal came first."""
        ...

    def stop(self, clean: bool) -> None:
        """Stop every worker; none is left running. ``clean``: the run ended normally, so
        take the workers' last updates and fail if one of them failed meanwhile."""
        ...


class AsyncLoop(LoopBase):
    """Runs ``algo.workers`` actor-learners of one agent for ``cfg.total_steps`` env steps,
    summed over the workers, on the backend ``algo.backend`` names. Each worker finishes the
    rollout it is in, so ``steps_done`` may exceed ``total_steps`` by less than
    ``workers * n_steps``."""

    agent_protocol = AsyncAgent
    agent: AsyncAgent
    env: gym.Env
    cpu_only = True  # the workers share CPU memory (processes), or ship CPU tensors (Ray)

    @staticmethod
    def make_env(cfg: Any) -> gym.Env:
        """One env of the config, for its spaces: every worker makes its own."""
        return make_env(cfg.env, cfg.seed)

    @staticmethod
    def spaces(env: gym.Env) -> tuple[gym.Space, gym.Space]:
        return env.observation_space, env.action_space

    @staticmethod
    def connect(cfg: Any) -> contextlib.AbstractContextManager[None]:
        """``algo.backend=ray``: a Ray cluster, joined or started before the run dir is
        written (an unreachable address or a missing extra is then a refusal), shut down
        or left after the run (``ray_workers.ray_cluster``)."""
        if cfg.algo.backend == "ray":
            from drlzoo.loops.ray_workers import ray_cluster  # only with the [ray] extra

            return ray_cluster(cfg.algo)
        return contextlib.nullcontext()

    def __init__(
        self,
        cfg: Any,
        agent: AsyncAgent,
        env: gym.Env,
        eval_env: gym.Env,
        storage: RolloutBuffer,  # one worker's store; each worker makes its own like it
        logger: RunLogger,
        device: torch.device,
        checkpoint_fn: Callable[[], None] | None = None,
        control: RunControl | None = None,
    ) -> None:
        super().__init__(cfg, agent, env, eval_env, storage, logger, device, checkpoint_fn,
                         control)
        self.workers: WorkerBackend
        if cfg.algo.backend == "ray":
            from drlzoo.loops.ray_workers import RayWorkers

            self.workers = RayWorkers(self)
        else:
            self.workers = ProcessWorkers(self)

    @property
    def worker_pids(self) -> list[int]:
        ready = self.workers.ready
        return [ready[i][0] for i in sorted(ready)]

    @property
    def worker_threads(self) -> list[int]:
        """``torch.get_num_threads()`` in each worker, as it reported when ready."""
        ready = self.workers.ready
        return [ready[i][1] for i in sorted(ready)]

    def checkpoint(self) -> None:
        if self.checkpoint_fn is not None:
            self.checkpoint_fn()
        self.last_checkpoint_step = self.state.step

    def record_episode(self, step: int, ret: float, length: int, game: float | None) -> None:
        """A worker's finished episode, at the global step its last update was counted at;
        ``game``: the raw score of the Atari game it ended (episodes are lives there)."""
        s = self.state
        s.episodes += 1
        s.last_episode_return = ret
        self.logger.scalars({"train/episode_return": ret,
                             "train/episode_length": float(length)}, step)
        if game is not None:
            self.logger.scalars({"train/game_score": game}, step)
        self.logger.postfix(ret=ret)

    # -- the loop ------------------------------------------------------------------------------
    def run(self) -> LoopState:
        self.start_clock()
        threads = torch.get_num_threads()
        if self.cfg.threads == "auto":  # evaluation acts on one observation at a time
            torch.set_num_threads(1)
        finished = clean = False
        try:
            self.workers.start()
            finished = self._train()
            clean = True
        finally:
            try:
                self.workers.stop(clean)
            finally:
                torch.set_num_threads(threads)
        if finished:
            self.finish()
        return self.state

    def _train(self) -> bool:
        """Until ``total_steps`` or ``eval.stop_return`` (True), or a stop signal (False)."""
        cfg, s, control, workers = self.cfg, self.state, self.control, self.workers
        if not self._wait_ready():
            self.stop_requested(s.eval_pending)  # a pending evaluation stays pending
            return False
        self.run_pending_evaluation()  # the workers wait for it: no update before go()
        workers.go()
        t_log, step_log = time.perf_counter(), s.step
        mark = s.step
        while True:
            workers.poll(0.02)
            before, mark = mark, s.step
            if crossed(before, s.step, cfg.log.every):
                t_log, step_log = self.log_scalars(t_log, step_log)
            else:
                self.logger.advance_to(s.step)
            done = s.step >= cfg.total_steps  # the workers stop by themselves there
            eval_due = crossed(before, s.step, cfg.eval.every) and not done
            if self.stop_requested(eval_due):  # before the evaluation: see LoopBase
                return False
            if done:
                return True
            ckpt_due = crossed(before, s.step, cfg.checkpoint.every)
            if eval_due or ckpt_due or control.checkpoint_requested:
                if not workers.pause():  # a stop signal came while the workers were parking
                    self.stop_requested(eval_due)
                    return False
                if eval_due:
                    self.evaluate()
                    if s.target_reached:  # eval.stop_return: this evaluation is the final one
                        return True
                if ckpt_due or control.checkpoint_requested:
                    self.checkpoint()
                    self.after_checkpoint_request()
                mark = s.step  # the steps of the pause belong to no other window
                workers.go()

    def _wait_ready(self) -> bool:
        """Wait until every worker has built its env and agent; False if a stop signal came
        first."""
        n = self.cfg.algo.workers
        while len(self.workers.ready) < n:
            if self.control.stop_signal is not None:
                return False
            self.workers.poll(0.05)
        threads = sorted(set(self.worker_threads))
        log.info("a3c: %d workers (pids %s), %s torch thread(s) each", n,
                 ", ".join(map(str, self.worker_pids)), "/".join(map(str, threads)))
        return True


class ProcessWorkers:
    """``algo.backend=processes``: Hogwild worker processes on this machine (the module
    docstring): theta, the statistics and the counters in shared memory, a pipe per worker
    for its messages."""

    def __init__(self, loop: AsyncLoop) -> None:
        self.loop = loop
        # Shared before anything else happens to the agent: a resume then restores the
        # checkpoint into the shared tensors, and no statistic is created later, in one
        # worker only.
        self._agent_state = loop.agent.share_memory_()
        self._procs: list[Any] = []  # mp.Process
        self._readers: dict[Connection, int] = {}
        self.ready: dict[int, tuple[int, int]] = {}

    def start(self) -> None:
        cfg, s = self.loop.cfg, self.loop.state
        ctx = mp.get_context("spawn")
        n = cfg.algo.workers
        self._control = ctx.RawArray("b", 2)  # stop = running = 0: the workers start parked
        self._progress = ctx.RawArray("q", 3 * n)
        self._base = (s.step, s.updates)
        self._readers = {}
        self.ready = {}
        shared = _Shared(cfg, type(self.loop.agent), self._agent_state, self._control,
                         self._progress, self._base, os.getpid())
        # Block the signals the workers ignore while they start: the mask is inherited, so
        # none can land before a worker ignores it; the main process then gets any that came
        # meanwhile once its mask is restored.
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, WORKER_SIGNALS)
        try:
            for i in range(n):
                reader, writer = ctx.Pipe(duplex=False)
                p = ctx.Process(target=_worker_main, name=f"a3c-worker-{i}", daemon=True,
                                args=(i, worker_seed(cfg.seed, i, s.step), shared, writer))
                p.start()
                writer.close()  # the worker has its own copy now
                self._procs.append(p)
                self._readers[reader] = i
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def go(self) -> None:
        self._control[RUNNING] = 1

    def pause(self) -> bool:
        """Park every worker after its current update, so that an evaluation or a checkpoint
        sees one theta at one step count."""
        self._control[RUNNING] = 0
        while True:
            parked = self._progress[PARKED::3]
            # A worker that exited cleanly has reached total_steps.
            if all(parked[i] or p.exitcode == 0 for i, p in enumerate(self._procs)):
                break
            if self.loop.control.stop_signal is not None:
                return False
            self.poll(PARK_POLL_S)
        self.poll(0)  # the counters now hold every applied update
        return True

    def stop(self, clean: bool) -> None:
        """Stop every worker and wait for it, SIGKILL any left after ``STOP_TIMEOUT_S``.
        Without ``clean`` their messages are dropped."""
        if not self._procs:
            return
        self._control[STOP] = 1
        self._control[RUNNING] = 1  # wakes the parked ones
        try:
            deadline = time.monotonic() + STOP_TIMEOUT_S
            # Keep reading meanwhile: a worker blocked on a full pipe would never exit.
            while any(p.is_alive() for p in self._procs) and time.monotonic() < deadline:
                if clean:
                    self.poll(0.01)
                else:
                    self._drain(0.01, handle=False)
            if clean:
                self.poll(0)
        finally:
            for p in self._procs:
                if p.is_alive():
                    log.warning("a3c worker %s did not stop within %g s: killing it", p.name,
                                STOP_TIMEOUT_S)
                    p.kill()
            for p in self._procs:
                p.join(timeout=5)
            for reader in self._readers:
                reader.close()
            self._procs, self._readers = [], {}

    # -- messages and worker health --------------------------------------------------------------
    def poll(self, timeout: float) -> None:
        """Handle the workers' messages (waiting up to ``timeout`` s for the first), fail on
        a dead worker, and read the counters."""
        self._drain(timeout)
        self._check_workers()
        p, (steps, updates), s = self._progress, self._base, self.loop.state
        s.step, s.updates = steps + sum(p[STEPS::3]), updates + sum(p[UPDATES::3])

    def _drain(self, timeout: float, handle: bool = True) -> None:
        """Read every message that is there, waiting up to ``timeout`` s for one (or for a
        worker to exit)."""
        if timeout > 0:
            running = [p.sentinel for p in self._procs if p.exitcode is None]
            mp_connection.wait([*self._readers, *running], timeout)
        for reader in list(self._readers):
            try:
                while reader.poll():
                    msg = reader.recv()
                    if handle:
                        self._handle(msg)
            except (EOFError, OSError):  # that worker is gone and said all it had to say
                reader.close()
                del self._readers[reader]

    def _handle(self, msg: tuple[Any, ...]) -> None:
        kind, index, *rest = msg
        if kind == "episode":
            self.loop.record_episode(*rest)
        elif kind == "metrics":
            self.loop.metrics.add({k: torch.tensor(v) for k, v in rest[0].items()})
        elif kind == "ready":
            self.ready[index] = (rest[0], rest[1])
        elif kind == "error":
            error_type, text, tb = rest
            if tb:
                log.error("a3c worker %d raised:\n%s", index, tb.rstrip())
            if error_type == NonFiniteError.__name__:
                raise NonFiniteError(f"a3c worker {index}: {text}")
            raise RunFailedError(f"a3c worker {index} failed: {text}")

    def _check_workers(self) -> None:
        for i, p in enumerate(self._procs):
            code = p.exitcode
            if code is None or code == 0:
                continue
            self._drain(0)  # a worker that raised sent its error before exiting: raises it
            raise RunFailedError(f"a3c worker {i} (pid {p.pid}) {_exit_reason(code)}")


def _exit_reason(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with status {code}"
