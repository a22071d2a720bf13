"""baselines/generalist_seeds.py: a run's policy is the checkpoint of its lowest held-out check."""

from __future__ import annotations

from pathlib import Path

import pytest

from .scripts import load_script


@pytest.fixture(scope="module")
def script():
    return load_script("generalist_seeds")


def _run(tmp_path, checks: list[tuple], saved: list[int], final: bool = True, name: str = "run"):
    """A run folder: its target.csv from ``checks`` (steps, ratio) or, marked, (steps, ratio, final),
    empty checkpoints of the ``saved`` steps and, if ``final``, policy.zip."""
    run = tmp_path / name
    (run / "checkpoints").mkdir(parents=True)
    marked = len(checks[0]) == 3
    head = "timesteps,rms_mm,rms_ratio" + (",final" if marked else "")
    (run / "target.csv").write_text(head + "\n" + "".join(f"{c[0]},{c[1]},{c[1]}" + (f",{c[2]}" if marked else "")
                                                           + "\n" for c in checks))
    for s in saved:
        (run / "checkpoints" / f"policy_{s}_steps.zip").write_bytes(b"")
    if final:
        (run / "policy.zip").write_bytes(b"")
    return run


def test_the_lowest_check_with_a_checkpoint_is_chosen(script, tmp_path) -> None:
    run = _run(tmp_path, [(100, 0.99), (200, 0.93), (300, 0.95), (400, 0.95)], saved=[100, 300, 400])
    best, path = script.chosen(run, script.read_checks(run))
    assert best["timesteps"] == 300 and path.name == "policy_300_steps.zip"  # 200 has no checkpoint; 300 < 400
    assert script.stats_of(path).name == "policy_vecnormalize_300_steps.pkl"


def test_the_final_policy_counts_for_the_last_check(script, tmp_path) -> None:
    run = _run(tmp_path, [(100, 0.99), (250, 0.9)], saved=[100])
    best, path = script.chosen(run, script.read_checks(run))
    assert best["timesteps"] == 250 and path == run / "policy.zip"
    assert script.stats_of(path) == run / "policy.vecnormalize.pkl"


def test_no_checkpoint_is_refused(script, tmp_path) -> None:
    run = _run(tmp_path, [(100, 0.99), (200, 0.9)], saved=[], final=False)
    with pytest.raises(ValueError, match="no held-out check with a finite ratio has its policy saved"):
        script.chosen(run, script.read_checks(run))


def test_the_final_row_is_the_saved_policy_and_the_last_check_its_checkpoint(script, tmp_path) -> None:
    """The last check flew the weights before PPO's last update (its checkpoint); the final row
    flew policy.zip itself: each row is the policy it flew."""
    run = _run(tmp_path, [(100, 0.99, 0), (200, 0.90, 0), (200, 0.95, 1)], saved=[100, 200], name="marked")
    best, path = script.chosen(run, script.read_checks(run))
    assert best["final"] == 0 and path.name == "policy_200_steps.zip"
    run = _run(tmp_path / "b", [(100, 0.99, 0), (200, 0.97, 0), (200, 0.90, 1)], saved=[100], name="marked")
    best, path = script.chosen(run, script.read_checks(run))
    assert best["final"] == 1 and path == run / "policy.zip"


def test_a_nan_check_is_never_chosen(script, tmp_path) -> None:
    run = _run(tmp_path, [(100, float("nan"), 0), (200, 1.0, 0), (300, 0.9, 0)], saved=[100, 200, 300], name="marked")
    best, path = script.chosen(run, script.read_checks(run))
    assert path.name == "policy_300_steps.zip"


def test_the_protocol_pick_is_the_lowest_worst_ratio_that_keeps_coverage(script) -> None:
    def row(steps: int, worst: float, keeps: bool) -> tuple[dict, Path]:
        return {"timesteps": float(steps), "rms_ratio": worst, "keeps_coverage": float(keeps)}, Path(f"p{steps}")

    rows = [row(1, 0.90, False), row(2, 0.95, True), row(3, 0.95, True), row(4, 1.10, True)]
    assert script.pick_by_worst(rows)[1] == Path("p2")  # 0.90 loses coverage; of the equals the earliest
    assert script.pick_by_worst([row(1, 1.2, False), row(2, 1.1, False)])[1] == Path("p2")  # none keeps it


def test_a_protocol_pick_takes_the_training_check_of_its_own_policy(script, tmp_path) -> None:
    """When the run's budget is a multiple of the check period, the last checkpoint and policy.zip
    share their steps: the table's check is the picked one's (a pick of policy.zip: the final row)."""
    run = _run(tmp_path, [(100, 0.99, 0), (200, 0.95, 0), (200, 0.90, 1)], saved=[100, 200], name="marked")
    rows = script.read_checks(run)
    final = {"timesteps": 200.0, "final": 1.0}
    assert script.check_of(rows, final, rows[0])["rms_ratio"] == 0.90
    assert script.check_of(rows, {"timesteps": 200.0, "final": 0.0}, rows[0])["rms_ratio"] == 0.95
    old = _run(tmp_path, [(100, 0.99), (200, 0.95)], saved=[100], name="old")  # no final column: by steps
    assert script.check_of(script.read_checks(old), final, rows[0])["rms_ratio"] == 0.95
    assert script.check_of(rows, {"timesteps": 300.0, "final": 1.0}, rows[0]) is rows[0]  # none: the default
