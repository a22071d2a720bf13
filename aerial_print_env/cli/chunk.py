"""``aerial-print chunk``: split a mesh into chunks the fleet can print; write the plan and its pictures."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import trimesh

    from ..config import Config
    from ..geometry.plan import ChunkPlan

import argparse
from pathlib import Path

from tqdm import tqdm

from .common import add_config_args, add_mesh_args, config_from_args, mesh_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``chunk`` subcommand."""
    p = subparsers.add_parser("chunk", help="chunk a mesh for a fleet (beam search over planar cuts)",
                              description=__doc__)
    add_mesh_args(p)
    add_config_args(p)
    p.add_argument("--out", type=Path, required=True, help="output folder (plan.json, chunks/, PNGs)")
    p.add_argument("--no-pictures", action="store_true", help="skip chunks.png and tree.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def format_table(plan: "ChunkPlan") -> str:
    """The plan as a text table: chunk, volume in litres, UAV, print order, base, and the unsupported
    overhang (cm^2) along the build direction of the slicer mode and along vertical, when analysed."""
    lines = [f"{'chunk':>5}  {'volume [L]':>10}  {'UAV':>3}  {'order':>5}  {'overhang [cm2]':>14}"
             f"  {'planar [cm2]':>12}  base"]
    for c in plan.chunks:
        base = "ground" if c.base_plane is None else f"cut n=({', '.join(f'{x:.2f}' for x in c.base_plane.normal)})"
        over = "-" if c.build is None else f"{c.build.chosen.overhang_m2 * 1e4:.2f}"
        planar = "-" if c.build is None else f"{c.build.candidate('planar').overhang_m2 * 1e4:.2f}"
        lines.append(f"{c.id:>5}  {c.volume_m3 / 1e-3:>10.3f}  {c.uav:>3}  {c.order:>5}  {over:>14}  {planar:>12}"
                     f"  {base}")
    lines.append(
        f"{len(plan.chunks)} chunks, total {plan.volumes_m3.sum() / 1e-3:.3f} L of {plan.mesh_volume_m3 / 1e-3:.3f} L,"
        f" CV {plan.cv:.3g}, cost {plan.cost:.3g}, phi_max {plan.phi_max * 57.29577951308232:.1f} deg"
    )
    return "\n".join(lines)


def chunk_to(mesh: "trimesh.Trimesh", config: "Config", out: Path, *, pictures: bool = True,
             progress: bool = True) -> tuple["ChunkPlan", list[Path]]:
    """Chunk ``mesh`` for ``config`` and write ``plan.json``, ``chunks/*.stl`` (and the PNGs) to ``out``.

    The one chunking path of the CLI, ``aerial-print plan`` and the benchmarks, so their figures agree.
    Returns the plan and the paths written.
    """
    from ..config import PLAN_CONFIG, save_config
    from ..geometry import chunk_mesh, save_plan
    from ..geometry.cost import fewest_equal_chunks
    from ..geometry.overhang import annotate_plan

    material = float(mesh.volume) * config.search.material_factor
    fits = material <= config.fleet.total_capacity_m3
    expected = fewest_equal_chunks(material, config.fleet.capacities_m3) if fits else 1
    bar = tqdm(total=max(1, expected - 1), desc="chunking (cuts)", unit="round", disable=not progress, leave=False)

    def on_round(i: int, tree: object) -> None:
        if bar.n >= bar.total:
            bar.total = bar.n + 1
        bar.update(1)
        bar.set_postfix_str(f"{len(tree.leaves)} chunks, cost {tree.cost:.2g}")

    try:
        plan = chunk_mesh(mesh, config, on_round=on_round)
    finally:
        bar.close()
    plan = annotate_plan(plan, config.slicer)  # each chunk's overhang and build direction for slicer.mode
    save_plan(plan, out)
    written = [out / "plan.json", out / "chunks", save_config(config, out / PLAN_CONFIG)]
    if pictures:
        from ..geometry.render import render_chunks, render_tree

        written += [render_chunks(plan, out / "chunks.png"), render_tree(plan, out / "tree.png")]
    return plan, written


def handler(args: argparse.Namespace) -> int:
    """Run the chunker and write ``plan.json``, ``chunks/*.stl``, ``chunks.png`` and ``tree.png``."""
    config = config_from_args(args)
    plan, written = chunk_to(mesh_from_args(args, config), config, args.out, pictures=not args.no_pictures,
                             progress=not args.quiet)
    print(format_table(plan))
    print("wrote " + ", ".join(str(w) for w in written))
    return 0
