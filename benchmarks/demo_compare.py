"""Compare a demo output folder with the committed one (``benchmarks/results/demo``), file by file.

    aerial-print demo --out out/demo && python benchmarks/demo_compare.py out/demo

Every committed file must be byte-identical in the new run, except for wall times: the report's
line of stage wall times and each print's ``metrics.json`` keys ``wall_seconds``,
``realtime_factor`` and ``setup_seconds``, which are compared with those removed. Prints one line
per file and exits 1 if any file differs beyond that.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "benchmarks" / "results" / "demo"
TIMING_KEYS = ("wall_seconds", "realtime_factor", "setup_seconds")


def without_timings(path: Path) -> bytes:
    """The file's bytes, with its wall times taken out (report line, metrics keys)."""
    if path.name == "report.md":
        return "\n".join(ln for ln in path.read_text().splitlines() if not ln.startswith("Stage wall times")).encode()
    if path.name == "metrics.json":
        data = json.loads(path.read_text())
        for key in TIMING_KEYS:
            data.pop(key, None)
        return json.dumps(data, sort_keys=True).encode()
    return path.read_bytes()


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print(__doc__)
        return 2
    new = Path(args[0])
    bad = 0
    for ref in sorted(p for p in COMMITTED.rglob("*") if p.is_file()):
        rel = ref.relative_to(COMMITTED)
        other = new / rel
        if not other.is_file():
            print(f"missing   {rel}")
            bad += 1
        elif other.read_bytes() == ref.read_bytes():
            print(f"identical {rel}")
        elif without_timings(other) == without_timings(ref):
            print(f"identical but wall times {rel}")
        else:
            print(f"DIFFERS   {rel}")
            bad += 1
    print(f"{bad} file(s) differ beyond wall times")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
