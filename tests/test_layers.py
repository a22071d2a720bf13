"""Dependencies run one way down the pipeline: no module imports a later stage, and every stage
imports on its own (no import cycle)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "aerial_print_env"
#: the pipeline, first stage first; a module may import its own stage and earlier ones
#: (viewer sits on sim, which it reads, and under envs, whose render_mode="human" uses it)
ORDER = ("data", "config", "figures", "geometry", "planning", "slicing", "flight", "sim", "viewer", "envs",
         "evaluation", "training", "report", "cli")
#: the known exceptions, each with its reason (the schedule takes its print times from the G-code)
ALLOWED = {
    ("planning", "slicing"): "print durations from the chunk's toolpath (planning.durations, planning.build)",
    ("planning", "flight"): "schedule.print_time: flown times the flown nozzle reference (planning.durations)",
}


def imported_stages(path: Path) -> list[tuple[int, str]]:
    """(line, stage) for every import of an ``aerial_print_env`` subpackage in one module."""
    rel = path.relative_to(PKG)
    here = list(rel.parent.parts)
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)] if node.level > 1 else here
                names = base + (node.module.split(".") if node.module else [])
                if not names:  # "from .. import sim": the imported names are the stages
                    out += [(node.lineno, a.name) for a in node.names]
                    continue
                out.append((node.lineno, names[0]))
            elif node.module and node.module.startswith("aerial_print_env."):
                out.append((node.lineno, node.module.split(".")[1]))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name.split(".")[1]) for a in node.names if a.name.startswith("aerial_print_env.")]
    return out


def test_no_module_imports_a_later_stage() -> None:
    rank = {name: i for i, name in enumerate(ORDER)}
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        stage = path.relative_to(PKG).parts[0].removesuffix(".py")
        if stage not in rank:
            continue
        for line, target in imported_stages(path):
            if target in rank and rank[target] > rank[stage] and (stage, target) not in ALLOWED:
                bad.append(f"{path.relative_to(PKG.parent)}:{line} imports {target} (a later stage than {stage})")
    assert not bad, "\n".join(bad)


def test_every_stage_is_a_package_or_module_of_the_order() -> None:
    found = {p.name.removesuffix(".py") for p in PKG.iterdir()
             if (p.is_dir() and (p / "__init__.py").is_file()) or (p.suffix == ".py" and p.name != "__init__.py")}
    assert found == set(ORDER)


@pytest.mark.parametrize("stage", [s for s in ORDER if (PKG / s).is_dir()])
def test_each_stage_imports_alone(stage: str) -> None:
    proc = subprocess.run([sys.executable, "-c", f"import aerial_print_env.{stage}"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
