"""Shared options of the ``aerial-print`` subcommands: which mesh, which fleet, which config file."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import trimesh

from ..config import Config, ConfigError, load_config

__all__ = ["add_mesh_args", "add_config_args", "config_from_args", "mesh_from_args", "parse_fleet"]

_FLEET = re.compile(r"^\s*(\d+)\s*[xX*]\s*(\d+(?:\.\d*)?|\.\d+)\s*$")


def parse_fleet(text: str) -> tuple[int, float]:
    """``'8x4'`` -> (8 UAVs, 4.0 litres each); a clear error for anything else."""
    m = _FLEET.match(text)
    if not m:
        raise ConfigError(f"--fleet must be NxL (N UAVs carrying L litres each, e.g. 8x4), got {text!r}")
    count, litres = int(m.group(1)), float(m.group(2))
    if count < 1 or litres <= 0:
        raise ConfigError(f"--fleet needs at least 1 UAV and a positive capacity, got {text!r}")
    return count, litres


def add_mesh_args(parser: argparse.ArgumentParser) -> None:
    """``--mesh PATH [--units m|mm] [--repair]`` or ``--builtin NAME`` (default: the config's mesh, else the dome)."""
    from ..geometry.builtins import BUILTINS

    group = parser.add_mutually_exclusive_group()
    group.add_argument("--mesh", type=Path, help="STL, OBJ or PLY file of a closed mesh")
    group.add_argument("--builtin", choices=sorted(BUILTINS), help="a built-in mesh")
    parser.add_argument("--units", choices=("m", "mm"), default=None,
                        help="units of --mesh (default: config's mesh_units)")
    parser.add_argument("--repair", action="store_true", default=None,
                        help="close small holes of an open mesh (pymeshfix) and report the changes, instead of"
                             " refusing it (config: mesh_repair: true)")
    parser.add_argument("--base-cut", type=float, default=None, metavar="MM",
                        help="cut the mesh's base flat MM millimetres above its lowest point and print on the cut,"
                             " for a part that touches the ground at a point (config: mesh_base_cut, in m)")


def add_config_args(parser: argparse.ArgumentParser) -> None:
    """``--config FILE``, ``--fleet NxL`` (overrides the config's fleet size and capacity), ``--seed N``."""
    parser.add_argument("--config", type=Path, help="YAML config (see configs/); defaults otherwise")
    parser.add_argument("--fleet", help="N UAVs carrying L litres each, e.g. 8x4 (overrides the config)")
    parser.add_argument("--seed", type=int, default=None, help="search seed (overrides the config)")


def config_from_args(args: argparse.Namespace) -> Config:
    """The Config given by ``--config``, with ``--fleet``, ``--seed`` and the mesh options applied."""
    overrides: dict = {}
    if getattr(args, "fleet", None):
        count, litres = parse_fleet(args.fleet)
        overrides["fleet"] = {"count": count, "capacity_l": [litres]}
    if getattr(args, "seed", None) is not None:
        if args.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {args.seed}")
        overrides.setdefault("search", {})["seed"] = args.seed
    if getattr(args, "mesh", None) is not None:
        overrides["mesh"] = str(args.mesh)
    elif getattr(args, "builtin", None):
        overrides["mesh"] = args.builtin
    if getattr(args, "units", None):
        overrides["mesh_units"] = args.units
    if getattr(args, "repair", None):
        overrides["mesh_repair"] = True
    if getattr(args, "base_cut", None) is not None:
        if not args.base_cut >= 0:
            raise ConfigError(f"--base-cut must be >= 0 mm, got {args.base_cut}")
        overrides["mesh_base_cut"] = args.base_cut / 1000.0
    return load_config(getattr(args, "config", None), overrides)


def mesh_from_args(args: argparse.Namespace, config: Config) -> trimesh.Trimesh:
    """The mesh named by the options or the config: a built-in name or a file path.

    With ``--repair`` (config ``mesh_repair``) an open mesh file has its small holes closed, and
    what changed is printed, so that a repaired mesh never passes unnoticed.
    """
    from ..geometry.builtins import BUILTINS, builtin_mesh
    from ..geometry.meshes import load_mesh

    name = config.mesh
    if getattr(args, "mesh", None) is None and name in BUILTINS:
        return builtin_mesh(name)
    path = Path(name)
    if not path.is_absolute() and getattr(args, "mesh", None) is None and getattr(args, "config", None):
        candidate = Path(args.config).parent / path
        path = candidate if candidate.exists() else path
    mesh = load_mesh(path, config.mesh_units, repair=config.mesh_repair, max_hole_share=config.mesh_repair_max_hole,
                     base_cut=config.mesh_base_cut)
    for change in ("repair", "base_cut"):
        if change in mesh.metadata:
            print(mesh.metadata[change].summary())
    return mesh
