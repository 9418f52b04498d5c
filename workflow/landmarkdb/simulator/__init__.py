"""The 2-D world simulator of thesis §8.1–8.2: random worlds, their visibility, plots and tables."""

from .generate import WorldGeometry, build_world, generate_world, world_rng
from .plot import plot_world
from .settings import SettingParams, parse_setting, settings_from_config
from .table import world_from_table, world_to_table

__all__ = [
    "SettingParams",
    "WorldGeometry",
    "build_world",
    "generate_world",
    "parse_setting",
    "plot_world",
    "settings_from_config",
    "world_from_table",
    "world_rng",
    "world_to_table",
]
