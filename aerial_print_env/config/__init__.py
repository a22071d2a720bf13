"""Validated configuration: YAML files (the packaged ones in ``aerial_print_env/data/configs``, linked
from the checkout's ``configs/``) load into frozen dataclasses."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..data import CONFIG_DIR, named_config
from .fleet import LITRE, ArmConfig, ExtruderConfig, FleetConfig, UAVConfig
from .flight import FlightConfig
from .schema import ConfigError, bounded, flag, from_mapping, merge, nested, read_yaml, to_mapping
from .search import SearchConfig
from .slicer import SlicerConfig
from .scenario import AeroConfig, FailureConfig, NoiseConfig, ScenarioConfig, WindConfig
from .env import EnvConfig
from .schedule import ScheduleConfig


@dataclass(frozen=True)
class Config:
    """The whole pipeline's configuration: mesh, fleet, search, slicer, flight."""

    mesh: str = "dome"
    mesh_units: str = "m"
    mesh_repair: bool = flag(False, doc="close the small holes of an open mesh file (pymeshfix) instead of"
                                    " refusing it, and report what changed; the CLI's --repair")
    mesh_repair_max_hole: float = bounded(0.05, lo=0.0, hi=1.0, lo_open=True,
                                          doc="largest hole mesh_repair closes: its flat cap's area as a share"
                                              " of the surface; a larger hole is refused")
    mesh_base_cut: float = bounded(0.0, lo=0.0, doc="cut a mesh file's base flat this far above its lowest point"
                                   " (m) and lower the part onto the cut, for a part that touches the ground at a"
                                   " point or a line (a scan's rounded base); 0: off; the CLI's --base-cut MM")
    fleet: FleetConfig = nested(FleetConfig)
    search: SearchConfig = nested(SearchConfig)
    slicer: SlicerConfig = nested(SlicerConfig)
    flight: FlightConfig = nested(FlightConfig)
    scenario: ScenarioConfig = nested(ScenarioConfig)
    env: EnvConfig = nested(EnvConfig)
    schedule: ScheduleConfig = nested(ScheduleConfig)

    def __post_init__(self) -> None:
        if self.mesh_units not in ("m", "mm"):
            raise ConfigError(f"config key 'mesh_units' must be 'm' or 'mm', got {self.mesh_units!r}")


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> Config:
    """Load a YAML config (defaults when ``path`` is None; a bare name such as ``dome`` is a packaged
    config, :data:`CONFIG_DIR`) with optional nested overrides."""
    if path is not None and not Path(path).exists() and Path(path).suffix == "" and named_config(str(path)):
        path = named_config(str(path))
    data: dict[str, Any] = read_yaml(path) if path is not None else {}
    if overrides:
        data = merge(data, overrides)
    return from_mapping(Config, data)


#: the name of the config a plan folder was made with (written by ``aerial-print chunk`` and ``plan``)
PLAN_CONFIG = "config.yaml"


def save_config(config: Config, path: str | Path) -> Path:
    """Write ``config`` as YAML that :func:`load_config` reads back to an equal Config (whole, or absent)."""
    import yaml

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("# the settings this plan was made with (aerial-print simulate uses them unless --config)\n"
                   + yaml.safe_dump(to_mapping(config), sort_keys=False))
    tmp.replace(path)
    return path


__all__ = [
    "CONFIG_DIR",
    "PLAN_CONFIG",
    "LITRE",
    "AeroConfig",
    "ArmConfig",
    "Config",
    "ConfigError",
    "EnvConfig",
    "FailureConfig",
    "NoiseConfig",
    "ScenarioConfig",
    "ScheduleConfig",
    "WindConfig",
    "ExtruderConfig",
    "FleetConfig",
    "FlightConfig",
    "SearchConfig",
    "SlicerConfig",
    "UAVConfig",
    "from_mapping",
    "load_config",
    "read_yaml",
    "save_config",
    "to_mapping",
]
