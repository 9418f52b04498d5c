"""Render presets (``render.presets.<name>`` of config.yaml): checks beyond the config schema."""

from __future__ import annotations

from .room import wall_slots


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


def preset_problems(config: dict) -> list[str]:
    """One line per geometric problem of any render preset of ``config`` (a validate_config check)."""
    return [p for name, preset in config["render"]["presets"].items() for p in check_preset(name, preset)]
