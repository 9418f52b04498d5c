"""Config validation with messages that name the offending key."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable

import jsonschema
import yaml


class ConfigError(ValueError):
    """An invalid config.yaml value; the message names every offending key."""


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "(top level)"


def schema_errors(config: dict, schema_path: str | os.PathLike) -> list[str]:
    """One line per violation of the JSON schema: 'key.path: what is wrong'."""
    with open(schema_path) as fh:
        schema = yaml.safe_load(fh)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    return [f"{_key(e.absolute_path)}: {_capped(e.message)}" for e in errors]


def _capped(message: str, limit: int = 300) -> str:
    """A schema message cut to ``limit`` characters (it repeats the offending value in full)."""
    return message if len(message) <= limit else f"{message[:limit]}... ({len(message)} characters)"


def validate_config(config: dict, schema_path: str | os.PathLike,
                    checks: Iterable[Callable[[dict], list[str]]] = ()) -> None:
    """Raise ConfigError listing every schema violation, else every problem that ``checks`` (the
    stages' checks across keys, e.g. render.presets.preset_problems) find."""
    problems = schema_errors(config, schema_path)
    if not problems:
        for check in checks:
            problems += check(config)
        if config["poses"]["downstream"] == "ours_refined" and not config["poses"]["refine"]["enabled"]:
            problems.append("poses.downstream: ours_refined needs poses.refine.enabled: true")
    if problems:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(problems))
