"""report.md assembly and the baselines' pictures."""

import numpy as np
import pytest

from aerial_print_env.evaluation.results import Results
from aerial_print_env.evaluation.tables import write_tables
from aerial_print_env.report import ReportIndex, write_report
from aerial_print_env.report.plots import plot_controller_bars, plot_layer_previews, plot_tracking


def _rec(rms):
    return {"rms_mm": rms, "shape_rms_mm": rms, "p95_mm": 1.5 * rms, "max_mm": 2 * rms, "within_1mm": 0.5,
            "within_2p5mm": 0.9, "coverage": 0.9, "precision": 0.8, "extrusion_error": 0.05, "unsupported": 0.0,
            "material_used_l": 0.1, "material_ratio": 1.0, "print_time_s": 10.0, "crashes": 0.0}


def _nonblank(path):
    import imageio.v3 as iio

    img = iio.imread(path)
    return img.std() > 1.0


def test_report_links_present_files_and_lists_missing(tmp_path):
    r = Results()
    r.add("se3", "disturbed", 1, _rec(2.0))
    r.add("residual", "disturbed", 1, _rec(1.0))
    write_tables(r, tmp_path)
    plot_controller_bars(r, tmp_path / "rms.png")
    idx = ReportIndex("Demo", headline={"chunks": "8"})
    idx.add("rms.png", "RMS deviation")
    idx.add("results.md", "Metrics")
    idx.add("gantt.png", "Schedule")
    idx.skip("video", "no EGL")
    text = write_report(tmp_path, idx).read_text()
    assert "![RMS deviation](rms.png)" in text and "| chunks | 8 |" in text
    assert "-50.0 %" in text  # the results table is inlined
    assert "gantt.png was not produced" in text and "video: no EGL" in text
    assert _nonblank(tmp_path / "rms.png")


def test_tracking_and_layer_plots(tmp_path):
    t = np.linspace(0, 1, 50)
    p = plot_tracking({"se3": (t, 0.003 * np.sin(t)[:, None] * np.ones(3)), "residual": (t, 0.001 * t)},
                      tmp_path / "track.png", bead_width_m=0.01)
    assert _nonblank(p)
    seg = np.array([[[0, 0], [1, 0]], [[1, 0], [1, 1]]], float)
    assert _nonblank(plot_layer_previews([("layer 0", seg), ("layer 5", seg * 0.5)], tmp_path / "l.png"))
    with pytest.raises(ValueError):
        plot_tracking({}, tmp_path / "x.png")


def test_print_quality_picture_marks_unsupported_beads(tmp_path):
    from aerial_print_env.report.plots import plot_print_quality

    rng = np.random.default_rng(0)
    c = rng.uniform(0, 0.2, size=(500, 3))
    dev = rng.uniform(0, 0.004, size=500)
    unsup = c[:, 2] > 0.18
    out = plot_print_quality({"se3": (c, dev, unsup), "se3_dob": (c, dev / 2, unsup)}, tmp_path / "q.png")
    assert _nonblank(out)
    with pytest.raises(ValueError, match="no print"):
        plot_print_quality({}, tmp_path / "none.png")
