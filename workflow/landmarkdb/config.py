"""Config validation with messages that name the offending key."""

from __future__ import annotations

import os

import jsonschema
import yaml

from .render.room import wall_slots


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


def check_preset(name: str, preset: dict) -> list[str]:
    """Geometric sanity of a render preset beyond the schema (everything inside the room)."""
    key = f"render.presets.{name}"
    X, Y, H = preset["room_size"]
    nx, ny = preset["grid"]["shape"]
    s = preset["grid"]["spacing"]
    ox, oy = preset["grid"]["origin"]
    problems = []
    x1, y1 = ox + (nx - 1) * s, oy + (ny - 1) * s
    if not (0 < ox and x1 < X and 0 < oy and y1 < Y):
        problems.append(f"{key}.grid: poses span x {ox}..{x1}, y {oy}..{y1} m, outside the room "
                        f"0..{X} x 0..{Y} m")
    if not 0 < preset["camera"]["height_m"] < H:
        problems.append(f"{key}.camera.height_m: must lie between floor and ceiling (0..{H} m)")
    for i, (bx0, by0, bx1, by1, bh) in enumerate(preset["obstacles"]):
        k = f"{key}.obstacles[{i}]"
        if not (0 <= bx0 < bx1 <= X and 0 <= by0 < by1 <= Y and 0 < bh <= H):
            problems.append(f"{k}: box [{bx0}, {by0}, {bx1}, {by1}, {bh}] must satisfy "
                            f"0 <= x_min < x_max <= {X}, 0 <= y_min < y_max <= {Y}, 0 < height <= {H}")
        elif bx0 - 0.1 < x1 and ox < bx1 + 0.1 and by0 - 0.1 < y1 and oy < by1 + 0.1:
            problems.append(f"{k}: box overlaps the pose grid (keep 0.1 m clear of every pose)")
    tex = preset["textures"]
    if tex["repeated_posters"] > tex["posters"]:
        problems.append(f"{key}.textures.repeated_posters: cannot exceed textures.posters")
    slots = 2 * (wall_slots(X) + wall_slots(Y))
    if tex["posters"] + min(tex["repeated_posters"], tex["posters"]) > slots:
        problems.append(f"{key}.textures.posters: {tex['posters']} posters plus "
                        f"{tex['repeated_posters']} copies exceed the {slots} poster slots of the walls")
    return problems


def validate_config(config: dict, schema_path: str | os.PathLike) -> None:
    """Raise ConfigError listing every schema violation and preset inconsistency."""
    problems = schema_errors(config, schema_path)
    if not problems:
        for name, preset in config["render"]["presets"].items():
            problems += check_preset(name, preset)
        if config["poses"]["downstream"] == "ours_refined" and not config["poses"]["refine"]["enabled"]:
            problems.append("poses.downstream: ours_refined needs poses.refine.enabled: true")
    if problems:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(problems))
