"""Deciding whether, and with which config, a run dir's checkpoint may be resumed.

Two ways in (docs/architecture.md, "Contracts"):

- the same command again, into a run dir that holds ``checkpoints/last.pt`` (e.g. with the
  same ``hydra.run.dir``): the composed config must equal the checkpoint's;
- ``resume=<run dir>``: the run continues with the checkpoint's own config, and only the keys
  given on the command line are compared with it.

Either way only ``RUNTIME_KEYS`` may change: ``total_steps`` (to extend a run; it may not drop
below the steps already done) and keys that choose where and how fast the same computation
runs, not what it computes.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from drlzoo.errors import ConfigError

RUNTIME_KEYS = ("total_steps", "resume", "threads", "device", "log.progress",
                # where a run is mirrored, not what it computes (runs/tracking.py)
                "log.wandb", "log.wandb_project", "log.wandb_entity", "log.wandb_group",
                "log.wandb_tags", "log.mlflow", "log.mlflow_uri", "log.mlflow_experiment")
# A config-group override names the group; what it chooses is the algorithm's name or the
# env's id (``algo=sac`` says nothing about ``algo.actor_lr``, which the run may have set).
GROUP_KEYS = {"algo": "algo.name", "env": "env.id"}


def override_keys(overrides: Iterable[str]) -> set[str]:
    """Dotted keys set by Hydra command-line overrides (``+a.b=1``, ``~c``, ``algo=sac``...)."""
    keys = set()
    for o in overrides:
        key = o.split("=", 1)[0].lstrip("+~")
        key = key.split("@", 1)[0]
        if not key.startswith("hydra."):
            keys.add(GROUP_KEYS.get(key, key))
    return keys


def flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for k, v in tree.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out if out or not prefix else {prefix: {}}
    return {prefix: tree}


def _covered(key: str, selected: set[str]) -> bool:
    return any(key == s or key.startswith(s + ".") for s in selected)


def _runtime(key: str) -> bool:
    return key in RUNTIME_KEYS


def resumed_config(
    saved: dict[str, Any],
    command: dict[str, Any],
    run_dir: Path,
    explicit: set[str] | None = None,
) -> dict[str, Any]:
    """The resolved config the resumed run continues with.

    ``saved`` is the checkpoint's config and ``command`` this command's; ``explicit`` is the
    set of keys given on the command line (``resume=`` mode) or None (same-command mode:
    every key is compared). Raises ConfigError naming every key that differs.
    """
    old, new = flatten(saved), flatten(command)
    keys = sorted(set(old) | set(new))
    if explicit is not None:
        keys = [k for k in keys if _covered(k, explicit)]
    changed = [k for k in keys if not _runtime(k) and old.get(k) != new.get(k)]

    def asked(key: str) -> Any:  # what the command asks for (a key it leaves alone: as is)
        return new.get(key) if explicit is None or _covered(key, explicit) else old.get(key)

    if {"algo.name", "env.id"} & set(changed):
        raise ConfigError(
            f"{run_dir} holds a run of algo={old.get('algo.name')} env={old.get('env.id')}; "
            f"this command asks for algo={asked('algo.name')} env={asked('env.id')}. "
            "Pick another hydra.run.dir to start a new run"
        )
    if changed:
        diffs = ", ".join(f"{k}: {old.get(k, '<unset>')} -> {new.get(k, '<unset>')}"
                          for k in changed)
        raise ConfigError(
            f"the config differs from the run in {run_dir}: {diffs}. Only "
            f"{', '.join(RUNTIME_KEYS[:1] + RUNTIME_KEYS[2:])} may change on resume; "
            "pick another hydra.run.dir to start a new run"
        )
    if explicit is None:
        return command
    merged = dict(saved)
    for key in RUNTIME_KEYS:
        if _covered(key, explicit) or key == "resume":
            _set(merged, key, _get(command, key))
    return merged


def _get(tree: dict[str, Any], key: str) -> Any:
    for part in key.split("."):
        tree = tree[part]
    return tree


def _set(tree: dict[str, Any], key: str, value: Any) -> None:
    *parents, last = key.split(".")
    for part in parents:
        tree[part] = dict(tree[part])
        tree = tree[part]
    tree[last] = value
