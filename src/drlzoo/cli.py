"""What the command lines share: ``--help`` texts, and bad input as one ``drlzoo: error:``
line (exit 2) instead of Hydra's or OmegaConf's multi-line reports.

``python -m drlzoo.train`` hands its arguments to Hydra. Before it does, ``check_overrides``
composes the same config with Hydra's compose API and turns each composition error into a
``ConfigError`` that names the problem and the valid choices: an unknown key (with the
closest keys of the schema, "did you mean ..."), an unknown algo or env (with the names),
a value of the wrong type (naming the key and the type), an override that does not parse.
Multirun (``-m``) sweeps are checked by Hydra's sweeper itself, so they are let through.

``key=value`` tools (``drlzoo.evaluate``, ``drlzoo.export``) parse into a dataclass with
``parse_key_values``, which gives the same messages.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

from omegaconf import MISSING as MISSING_VALUE
from omegaconf import OmegaConf
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

from drlzoo.errors import ConfigError

T = TypeVar("T")

# Hydra's own flags that are not overrides (``--cfg job``, ``--info``, ...): no pre-check.
HYDRA_FLAGS = ("-m", "--multirun", "-c", "--cfg", "--info", "-i", "--hydra-help", "-p",
               "--package", "--resolve", "--run", "-r", "--shell-completion", "-sc",
               "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd",
               "--experimental-rerun")
# Groups users select; drlzoo_schema and schema/ are internal, tuned/ applies itself.
USER_GROUPS = ("algo", "env", "sweep")


def configs_dir() -> Path:
    """The Hydra config tree as installed (``drlzoo.configs``)."""
    import drlzoo.configs

    return Path(next(iter(drlzoo.configs.__path__)))


def did_you_mean(key: str, valid: Sequence[str]) -> str:
    """`` did you mean `x`?`` for the closest names in ``valid``, else the whole list."""
    close = difflib.get_close_matches(key, list(valid), n=3, cutoff=0.6)
    if close:
        return "; did you mean " + " or ".join(f"`{c}`" for c in close) + "?"
    return f"; valid: {', '.join(sorted(valid))}"


def group_options(group: str) -> list[str]:
    """The config names of a group folder (``algo`` -> a2c, a3c, ...)."""
    return sorted(p.stem for p in (configs_dir() / group).glob("*.yaml"))


def _key_descriptions() -> list[tuple[str, str]]:
    """``(dotted key, comment)`` of every commented key of ``config.yaml`` outside hydra:,
    so the help text and the shipped defaults cannot drift apart."""
    out: list[tuple[str, str]] = []
    parent = ""
    for line in (configs_dir() / "config.yaml").read_text().splitlines():
        m = re.match(r"^( *)(\w+):\s*(.*?)\s*(?:#\s*(.*))?$", line)
        if not m or line.lstrip().startswith("#"):
            continue
        indent, key, value, comment = m.groups()
        if not indent:
            if key in ("defaults", "hydra"):
                parent = "-"
                continue
            parent = key if not value else ""
            if value and comment:
                out.append((key, comment))
        elif parent and parent != "-" and len(indent) == 2 and comment:
            out.append((f"{parent}.{key}", comment))
    return out


def train_help() -> str:
    """``python -m drlzoo.train --help``."""
    lines = [
        "usage: python -m drlzoo.train [key=value ...]   (also: drlzoo-train)",
        "       python -m drlzoo.train -m key=a,b ...     (a sweep: Hydra multirun)",
        "",
        "Trains one agent; every setting is a key=value override of configs/config.yaml,",
        "checked against its schema. The run dir is runs/<Env>/<algo>/<time>_seed<k>.",
        "",
        "Config groups (pick one option each):",
    ]
    for group in USER_GROUPS:
        prefix = "+sweep=" if group == "sweep" else f"{group}="
        lines.append(f"  {prefix}<{'|'.join(group_options(group))}>")
    lines += [
        "  tuned/<algo>_<Env>.yaml is applied by itself when it exists (~tuned: leave it out)",
        "",
        "Keys (algo.<key> and env.<key> set the chosen algo's and env's own keys):",
    ]
    keys = _key_descriptions()
    width = max(len(k) for k, _ in keys) + 2
    lines += [f"  {k.ljust(width)}{desc}" for k, desc in keys]
    lines += [
        "",
        "Examples:",
        "  python -m drlzoo.train algo=td3 env=HalfCheetah seed=1",
        "  python -m drlzoo.train algo=dqn env=CartPole total_steps=50000 eval.stop_return=475",
        "  python -m drlzoo.train resume=runs/HalfCheetah-v5/td3/<run>   # continue a run",
        "  python -m drlzoo.train -m algo=td3,sac env=Pendulum seed=0,1,2 hydra/launcher=joblib",
        "Hydra's own options: --hydra-help; a config without running: --cfg job.",
    ]
    return "\n".join(lines)


def _override_key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("~+")


def _bad_override(overrides: Sequence[str]) -> tuple[str, str]:
    """The first override Hydra's grammar rejects, and the parser's first line."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    for o in overrides:
        try:
            parser.parse_overrides([o])
        except Exception as e:
            return o, str(e).splitlines()[0]
    return " ".join(overrides), "cannot parse"


def _valid_keys(overrides: Sequence[str], parent: str) -> list[str]:
    """The keys under ``parent`` ('' for the top) of the config that the group selections
    among ``overrides`` compose (no other override, so that the bad one is left out)."""
    groups = [o for o in overrides if "=" in o and _override_key(o) in USER_GROUPS[:2]
              and not o.startswith(("+", "~"))]
    cfg = _compose(groups)
    node = OmegaConf.select(cfg, parent) if parent else cfg
    return [str(k) for k in node] if node is not None else []


def _compose(overrides: Sequence[str]) -> Any:
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from drlzoo.registry import register_configs

    register_configs()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module="drlzoo.configs", version_base=None):
            return compose(config_name="config", overrides=list(overrides),
                           return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()


def composition_error(e: Exception, overrides: Sequence[str]) -> ConfigError:
    """Hydra's (or OmegaConf's) composition error as one line naming the bad override and
    the valid choices."""
    from hydra.errors import MissingConfigException, OverrideParseException

    if isinstance(e, MissingConfigException):
        m = re.search(r"Could not find '([^']+)/([^']+)'", str(e))
        group, name = m.groups() if m else ("config", "?")
        options = list(e.options or group_options(group))
        return ConfigError(f"unknown {group} {name!r}{did_you_mean(name, options)}")
    if isinstance(e, OverrideParseException):
        override, why = _bad_override(overrides)
        return ConfigError(f"cannot parse the override {override!r}: {why}")
    cause = e if isinstance(e, OmegaConfBaseException) else e.__cause__
    if isinstance(cause, OmegaConfBaseException) and cause.full_key:
        key = str(cause.full_key)
        override = next((o for o in overrides if _override_key(o) == key), key)
        first = str(cause).splitlines()[0]
        if "not in" in first or "Could not override" in str(e) or "Missing key" in first:
            parent, _, leaf = key.rpartition(".")
            valid = _valid_keys(overrides, parent)
            return ConfigError(f"unknown key {key!r}{did_you_mean(leaf, valid)}")
        return ConfigError(f"{override}: {first}")
    lines = [line.strip() for line in str(e).split("Config search path")[0].splitlines()]
    return ConfigError("; ".join(line for line in lines if line) or type(e).__name__)


def check_overrides(overrides: Sequence[str]) -> None:
    """Compose ``overrides`` as ``python -m drlzoo.train`` would; raise one ``ConfigError``
    (``composition_error``) if Hydra cannot."""
    from hydra.errors import HydraException

    try:
        _compose(overrides)
    except (HydraException, OmegaConfBaseException) as e:
        raise composition_error(e, overrides) from None


def check_run_dir(path: Path | str) -> None:
    """Hydra would ``mkdir`` a run dir that is a file and fail with a traceback."""
    if Path(path).is_file():
        raise ConfigError(f"hydra.run.dir={path}: that is a file, not a run dir")


def pre_check(argv: Sequence[str]) -> None:
    """``--help`` (print and exit 0) and ``check_overrides`` (one line and exit 2) for the
    trainer's arguments; anything with Hydra's own flags goes to Hydra untouched."""
    if any(a in ("-h", "--help") for a in argv):
        print(train_help())
        sys.exit(0)
    if any(a.split("=", 1)[0] in HYDRA_FLAGS for a in argv):
        return
    try:
        for a in argv:
            if a.startswith("hydra.run.dir="):
                check_run_dir(a.split("=", 1)[1])
        check_overrides(argv)
    except ConfigError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(2)


def key_values_help(prog: str, schema: type, doc: str | None) -> str:
    """``--help`` of a ``key=value`` tool: its docstring's first paragraph and the keys of
    its schema dataclass with their defaults."""
    lines = [f"usage: python -m {prog} key=value ...", ""]
    if doc:
        lines += [doc.strip().split("\n\n")[0], ""]
    lines.append("Keys (default):")
    for f in dataclasses.fields(schema):
        if f.default is not dataclasses.MISSING and f.default is not MISSING_VALUE:
            default = repr(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            default = repr(f.default_factory())
        else:
            default = "(required)"
        lines.append(f"  {f.name:<12} {default}")
    return "\n".join(lines)


def parse_key_values(schema: type[T], argv: Sequence[str], prog: str,
                     doc: str | None = None) -> T:
    """``key=value`` arguments into an instance of the dataclass ``schema``, checked by
    OmegaConf; ``--help`` prints ``key_values_help`` and exits 0; a bad key or value is one
    ``ConfigError`` naming it (an unknown key with the closest valid ones)."""
    if any(a in ("-h", "--help") for a in argv):
        print(key_values_help(prog, schema, doc))
        sys.exit(0)
    names = [f.name for f in dataclasses.fields(schema)]  # type: ignore[arg-type]
    for a in argv:
        if "=" not in a:
            raise ConfigError(f"arguments are key=value, got {a!r} (keys: {', '.join(names)})")
        key = a.split("=", 1)[0]
        if key not in names:
            raise ConfigError(f"unknown key {key!r}{did_you_mean(key, names)}")
    try:
        node = OmegaConf.merge(OmegaConf.structured(schema), OmegaConf.from_dotlist(list(argv)))
        cfg = OmegaConf.to_object(node)
    except MissingMandatoryValue as e:
        raise ConfigError(f"{e.full_key}=... is required (python -m {prog} --help)") from None
    except OmegaConfBaseException as e:
        key = str(e.full_key or "")
        raise ConfigError(f"wrong value for {key}: {str(e).splitlines()[0]}"
                          if key else str(e).splitlines()[0]) from None
    assert isinstance(cfg, schema)
    return cfg
