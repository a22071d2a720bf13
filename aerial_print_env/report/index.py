"""The report folder's ``report.md``: headline figures, then each picture and table, linked.

Only files that exist in the folder are linked (a stage that failed or was skipped is listed
under "missing" with the reason), so the index never points at nothing.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Figure:
    """A picture (or table, for a .md/.csv file) of the report, relative to the report folder."""

    file: str
    title: str
    caption: str = ""


@dataclass
class ReportIndex:
    """What goes into report.md, collected as the stages run."""

    title: str
    headline: dict[str, str] = field(default_factory=dict)
    figures: list[Figure] = field(default_factory=list)
    missing: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def add(self, file: str, title: str, caption: str = "") -> None:
        self.figures.append(Figure(file, title, caption))

    def skip(self, what: str, why: str) -> None:
        self.missing[what] = why


def _embed(root: Path, fig: Figure) -> list[str]:
    path = root / fig.file
    lines = [f"## {fig.title}", ""]
    if path.suffix.lower() == ".png":
        lines.append(f"![{fig.title}]({fig.file})")
    elif path.suffix.lower() == ".md":
        lines.append(path.read_text().rstrip())
        lines += ["", f"([{fig.file}]({fig.file}))"]
    else:
        lines.append(f"[{fig.file}]({fig.file})")
    if fig.caption:
        lines += ["", fig.caption]
    return lines + [""]


def write_report(root: str | Path, index: ReportIndex) -> Path:
    """Write ``root/report.md`` from ``index``; figures whose files are absent are listed as missing."""
    root = Path(root)
    lines = [f"# {index.title}", ""]
    if index.headline:
        lines += ["| figure | value |", "|---|---:|"]
        lines += [f"| {k} | {v} |" for k, v in index.headline.items()]
        lines.append("")
    missing = dict(index.missing)
    present = []
    for fig in index.figures:
        if (root / fig.file).is_file():
            present.append(fig)
        else:
            missing.setdefault(fig.title, f"{fig.file} was not produced")
    if present:
        lines += ["Contents: " + ", ".join(f"[{f.title}](#{_anchor(f.title)})" for f in present), ""]
    for fig in present:
        lines += _embed(root, fig)
    for note in index.notes:
        lines += [note, ""]
    if missing:
        lines += ["## Missing", ""] + [f"- {k}: {v}" for k, v in missing.items()] + [""]
    path = root / "report.md"
    tmp = path.with_name("report.md.tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, path)
    return path


def _anchor(title: str) -> str:
    return "".join(c for c in title.lower().replace(" ", "-") if c.isalnum() or c == "-")
