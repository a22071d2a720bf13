"""The whole shelter print: ``aerial-print simulate`` on the shelter's plan, its setup, peak memory and figures.

    python benchmarks/bench_shelter_print.py --plan /tmp/shelter            # plans it first if absent
    python benchmarks/bench_shelter_print.py --plan /tmp/shelter --wall-limit 1800   # stop (Ctrl-C) after 30 min

Runs ``aerial-print plan --config configs/shelter.yaml --slice --out PLAN`` when PLAN has no
schedule.json, then ``aerial-print simulate PLAN`` (the plan's own config, ``nominal``) in a child
process, and writes ``report.md`` and the run's ``metrics.json`` into ``--out``
(``benchmarks/results/shelter_print``): the simulated print time against the plan's makespan,
the nozzle RMS, coverage, the most UAVs printing at once (from the chunks' print intervals),
crashes, setup time and the child's peak resident memory (``ru_maxrss``). With ``--wall-limit``
the child is interrupted after that many wall seconds (it still writes its files); the report
then says the print is partial and how far it got.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def most_at_once(chunks: dict, now: float, crashes: list[dict] = ()) -> int:
    """The most chunks printing at the same time, from their (start_s, end_s) intervals (a print
    whose UAV crashed ends at the crash, one not ended yet runs to ``now``)."""
    crashed = {int(e["chunk"]): float(e["time_s"]) for e in crashes}
    ev = []
    for k, c in chunks.items():
        s, e = c.get("start_s"), c.get("end_s")
        if s is not None:
            end = e if e is not None else crashed.get(int(k), now)
            ev += [(float(s), 1), (float(end), -1)]
    best = cur = 0
    for _, d in sorted(ev, key=lambda x: (x[0], x[1])):
        cur += d
        best = max(best, cur)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plan", type=Path, required=True, help="the shelter's plan folder (made if absent)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "shelter_print")
    ap.add_argument("--scenario", default="nominal")
    ap.add_argument("--wall-limit", type=float, default=0.0, help="interrupt the print after this many wall s")
    ap.add_argument("--log", type=Path, help="the simulate run's progress bar and output (default: OUT/sim.log)")
    args = ap.parse_args()
    exe = [sys.executable, "-m", "aerial_print_env.cli.main"]
    if not (args.plan / "schedule.json").is_file():
        subprocess.run([*exe, "plan", "--config", str(ROOT / "configs" / "shelter.yaml"), "--slice", "--no-pictures",
                        "--quiet", "--out", str(args.plan)], check=True)
    sim_out = args.plan / f"sim_{args.scenario}"
    args.out.mkdir(parents=True, exist_ok=True)
    log = args.log or args.out / "sim.log"
    cmd = [*exe, "simulate", str(args.plan), "--scenario", args.scenario, "--out", str(sim_out)]
    t0 = time.perf_counter()
    with log.open("w") as fh:
        # a background shell starts children with SIGINT ignored: restore it, or --wall-limit cannot stop the print
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            proc.wait(timeout=args.wall_limit or None)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)  # the run writes its files for what was printed
            proc.wait()
    wall = time.perf_counter() - t0
    peak_gb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024 / 1e9
    metrics = json.loads((sim_out / "metrics.json").read_text())
    shutil.copy(sim_out / "metrics.json", args.out / "metrics.json")
    w = metrics["whole"]
    crashes = w.get("crash_events", [])
    done = sum(1 for c in metrics["chunks"].values() if c.get("state") == "done")
    partial = bool(metrics["interrupted"]) or done < len(metrics["chunks"])
    how = f"PARTIAL: stopped at {metrics['sim_seconds']:.0f} simulated s" if partial else "whole"
    lines = [
        f"# python benchmarks/bench_shelter_print.py --plan {args.plan} --scenario {args.scenario}"
        + (f" --wall-limit {args.wall_limit:g}" if args.wall_limit else ""),
        f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {wall:.0f} s wall, exit {proc.returncode}",
        "",
        f"The shelter print ({how}) in `{metrics['scenario']}`, `{' '.join(['aerial-print', *cmd[3:]])}`:",
        "",
        "| figure | value |",
        "|---|---|",
        f"| chunks done | {done} of {len(metrics['chunks'])} |",
        f"| simulated print time | {metrics['sim_seconds']:.0f} s ({metrics['sim_seconds'] / 3600:.2f} h) |",
        f"| plan's makespan | {metrics['makespan_planned_s']:.0f} s ({metrics['makespan_planned_s'] / 3600:.2f} h) |",
        f"| nozzle RMS (beads against their G-code move) | {w['rms_mm']:.2f} mm |",
        f"| coverage | {w['coverage']:.3f} |",
        f"| most UAVs printing at once | {most_at_once(metrics['chunks'], metrics['sim_seconds'], crashes)} |",
        f"| crashes | {w['crashes']} |",
        f"| setup (env built; tracks come later, per chunk) | {metrics['setup_seconds']:.1f} s |",
        f"| wall time of the print | {metrics['wall_seconds']:.0f} s ({metrics['realtime_factor']:.1f}x real time) |",
        f"| peak resident memory | {peak_gb:.2f} GB |",
        "",
    ]
    (args.out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
