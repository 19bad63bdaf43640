"""Run a command-line entry point in a forked copy of the test process.

A fresh ``python -m drlzoo.train`` spends seconds importing torch, Hydra and the agents
before it answers a bad override (~3 s idle on the 2-core CI machine, most of a bad-input
test). A fork of the test process, which has them imported already, answers in a fraction
of that. The child runs the same ``main()`` that ``python -m`` runs, with its own argv,
working dir, stdout and stderr, and ends with that ``main``'s exit status, so the parent
sees what a shell would: ``run_main`` returns a ``subprocess.CompletedProcess``.

What a fork does not exercise is the process itself: the interpreter start (``-m``, the
imports), signals sent to it, capabilities dropped at an exec. The tests of those keep
``subprocess`` (``tests/README.md`` lists which).
"""

from __future__ import annotations

import importlib
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from hydra.core.global_hydra import GlobalHydra


def _child(module: str, args: Sequence[str], cwd: Path | str | None,
           preexec_fn: Callable[[], None] | None, out: int, err: int) -> int:
    """In the forked child: become ``python -m module *args`` and return its exit status."""
    os.dup2(out, 1)
    os.dup2(err, 2)
    # Fresh text streams on the new descriptors: pytest's capture objects stay behind.
    sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115 (closed by os._exit)
    sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
    # Signals as a fresh interpreter has them (pytest or xdist may have changed them).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if cwd is not None:
        os.chdir(cwd)
    sys.path.insert(0, os.getcwd())  # as ``python -m`` puts the working dir first
    if preexec_fn is not None:
        preexec_fn()
    GlobalHydra.instance().clear()  # a test's compose may have left Hydra initialised
    main = importlib.import_module(module).main
    sys.argv = [str(Path(sys.modules[module].__file__ or module)), *args]
    try:
        main()
        return 0
    except SystemExit as e:
        if e.code is None or isinstance(e.code, int):
            return e.code or 0
        print(e.code, file=sys.stderr)
        return 1
    except BaseException:
        traceback.print_exc()
        return 1


def run_main(module: str, *args: str, cwd: Path | str | None = None, timeout: float = 120,
             preexec_fn: Callable[[], None] | None = None) -> subprocess.CompletedProcess[str]:
    """``subprocess.run([python, "-m", module, *args], capture_output=True, text=True, cwd=,
    timeout=, preexec_fn=)``, in a fork of this process; ``module`` must have a
    ``main()`` that reads ``sys.argv``."""
    cmd = [sys.executable, "-m", module, *args]
    # Imported here, once per test process, so no fork pays for the imports again.
    importlib.import_module(module)
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # pragma: no cover (the child's exit status is what is tested)
            code = 1
            try:
                code = _child(module, args, cwd, preexec_fn, out.fileno(), err.fileno())
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(code)
        deadline = time.monotonic() + timeout
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                raise subprocess.TimeoutExpired(cmd, timeout)
            time.sleep(0.005)
        code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return subprocess.CompletedProcess(cmd, code, out.read().decode(), err.read().decode())
