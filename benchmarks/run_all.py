"""Rerun every benchmark and keep what each printed under ``benchmarks/results/``.

    python benchmarks/run_all.py                     # all of them, one after the other (tens of minutes)
    python benchmarks/run_all.py --only env deposition
    python benchmarks/run_all.py --list

Each benchmark runs in its own process, alone (timings are wall-clock: run it on a quiet
machine), and its standard output goes to ``benchmarks/results/<name>.txt`` with the command and
the date on top; benchmarks that write their own files (JSON, Markdown) write them there too. A
benchmark that fails is reported and the others still run; the exit status is then 1. The
README's benchmark tables are copied from these files.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

#: name -> the benchmark's arguments (its script is HERE / the first item)
BENCHMARKS: dict[str, list[str]] = {
    "airframe": ["airframe.py"],
    "chunker": ["bench_chunker.py", "--repeat", "1"],
    "schedule": ["bench_schedule.py", "--jobs", "3"],  # its cases in 3 processes (the figures do not change)
    "schedule_dome": ["bench_schedule.py", "--only", "dome"],  # the dome's row alone (a minute)
    "slicer": ["bench_slicer.py", "--repeat", "3"],
    "tracking": ["bench_tracking.py", "--out", str(RESULTS / "tracking")],
    "env": ["bench_env.py", "--seconds", "60"],  # each case's window: 60 simulated s
    "concurrent": ["bench_concurrent.py"],  # the whole ring print in nominal, disturbed and windy
    "vector": ["bench_vector.py", "--repeats", "10"],  # ten interleaved rounds: a shared machine moves the ratio
    "vector_sites": ["bench_vector.py", "--repeats", "10", "--rotor-wrench", "sites"],  # the world's rotors as sites
    "mujoco_share": ["mujoco_share.py"],  # where MuJoCo's time goes in the batched world (the transmission)
    "vector_memory": ["vector_memory.py"],  # the batched env's memory as its lanes meet the plan's chunks
    "structures": ["bench_structures.py", "--new", "10", "--cached", "100"],
    "aero": ["bench_aero.py"],
    "separation": ["bench_separation.py", "--json", str(RESULTS / "separation.json"),
                   "--figure", str(HERE.parent / "docs" / "img" / "separation.png")],
    "deposition": ["bench_deposition.py", "--label", "current", "--out", str(RESULTS / "bench_deposition.json")],
    "print_quality_offsets": ["print_quality_offsets.py", "--out", str(RESULTS / "print_quality_offsets.md")],
    "training": ["bench_training.py"],
    "multidof_overhang": ["bench_multidof_overhang.py", "--slice"],
    "multidof": ["bench_multidof.py"],
    "recording": ["bench_recording.py", "--seconds", "40", "--repeat", "5"],
    # the whole shelter print (plans it first: ~7 min; then 17 simulated hours, about 2 h of wall time on one core)
    "shelter_print": ["bench_shelter_print.py", "--plan", "/tmp/shelter_print_plan"],
    # where the shelter's schedule gap comes from (reads the plan shelter_print made: run that first)
    "schedule_gap": ["schedule_gap.py", "--plan", "/tmp/shelter_print_plan",
                     "--config", str(HERE.parent / "configs" / "shelter.yaml")],
    # chunk pairs whose material would rise into the other's rotors, and the print's crashes (after shelter_print)
    "shelter_clearance": ["shelter_clearance.py", "--plan", "/tmp/shelter_print_plan",
                          "--sim", "/tmp/shelter_print_plan/sim_nominal", "--arms", "0.65", "0.75", "0.85"],
    # how far behind its plan the shelter print ran, chunk by chunk (after shelter_print)
    "shelter_lateness": ["shelter_lateness.py", "--plan", "/tmp/shelter_print_plan",
                         "--sim", "/tmp/shelter_print_plan/sim_nominal"],
    "base_cut": ["bench_base_cut.py"],  # the Stanford bunny: repaired, base cut flat, planned, sliced, printed
    "rllib": ["bench_rllib.py", "--out", str(RESULTS / "rllib_smoke.json")],  # needs the [rllib] extra
}


def run(name: str) -> bool:
    """Run one benchmark, its output into ``results/<name>.txt``; whether it succeeded."""
    args = BENCHMARKS[name]
    cmd = [sys.executable, str(HERE / args[0]), *args[1:]]
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"{name}.txt"
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    shown = " ".join(["python", f"benchmarks/{args[0]}", *args[1:]]).replace(str(HERE.parent) + "/", "")
    head = f"# {shown}\n# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {wall:.0f} s, exit {proc.returncode}\n"
    tmp = out.with_suffix(".txt.tmp")
    tmp.write_text(head + proc.stdout + (("\n# stderr (tail)\n" + proc.stderr[-4000:]) if proc.returncode else ""))
    tmp.replace(out)  # an interrupted run never leaves half a file
    status = "ok" if proc.returncode == 0 else "FAILED"
    print(f"{name:<22} {status:<7} {wall:7.0f} s  -> {out.relative_to(HERE.parent)}",
          flush=True)
    return proc.returncode == 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS), default=None)
    ap.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    args = ap.parse_args()
    if args.list:
        for name, a in BENCHMARKS.items():
            print(f"{name:<22} python benchmarks/{' '.join(a)}")
        return 0
    ok = [run(name) for name in (args.only or list(BENCHMARKS))]
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
