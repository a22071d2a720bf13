"""benchmarks/training_compare.py: a rerun's held-out checks and weights against the committed ones."""

from __future__ import annotations

import zipfile

from tests.baselines.scripts import load_script

CSV = "timesteps,wall_s,rms_mm,rms_ratio\n15360,9.6,1.03882,1.00036\n30720,17.8,1.0098,0.972421\n"


def _zip(path, weights: bytes) -> None:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", str(path))  # paths and dates: not compared
        z.writestr("policy.pth", weights)
        z.writestr("policy.optimizer.pth", b"adam")


def test_wall_times_may_differ_and_nothing_else(tmp_path, capsys) -> None:
    mod = load_script("training_compare", "benchmarks")
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    committed = tmp_path / "target_s1.csv"
    committed.write_text(CSV)
    (run / "target.csv").write_text(CSV.replace("9.6", "8.1").replace("17.8", "13.0"))  # another machine's speed
    _zip(run / "checkpoints" / "policy_30720_steps.zip", b"net")
    _zip(tmp_path / "shipped.zip", b"net")
    args = [str(run), str(committed), "--checkpoint", "30720", "--policy", str(tmp_path / "shipped.zip")]
    assert mod.main(args) == 0
    assert "the same, wall times aside" in capsys.readouterr().out
    (run / "target.csv").write_text(CSV.replace("1.0098", "1.0099"))  # a check that moved
    assert mod.main(args) == 1 and "check 1 (steps 30720)" in capsys.readouterr().out
    (run / "target.csv").write_text(CSV)
    _zip(tmp_path / "shipped.zip", b"other net")
    assert mod.main(args) == 1 and "policy.pth differs" in capsys.readouterr().out
    (run / "target.csv").write_text(CSV.split("\n")[0] + "\n" + CSV.split("\n")[1] + "\n")  # a check missing
    assert mod.main([str(run), str(committed)]) == 1 and "1 checks in the run, 2 committed" in capsys.readouterr().out
    (run / "checkpoints" / "policy_30720_steps.zip").unlink()  # no such checkpoint: named, not a traceback
    assert mod.main(args) == 1 and "missing: " in capsys.readouterr().out
