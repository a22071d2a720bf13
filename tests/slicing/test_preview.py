"""Layer previews: a PNG of spread layers; a toolpath without material is refused."""

from __future__ import annotations

import pytest

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.slicing.preview import pick_layers, preview_layers
from aerial_print_env.slicing.slicer import slice_chunk
from aerial_print_env.slicing.toolpath import Toolpath


def test_pick_layers_spreads_first_to_last(cylinder_chunk) -> None:
    tp = slice_chunk(cylinder_chunk, SlicerConfig())
    assert pick_layers(tp) == [0, 5, 9, 14]
    assert pick_layers(tp.select(tp.layer < 2)) == [0, 1]


@pytest.mark.parametrize("mode", ["planar", "base-parallel"])
def test_preview_png_is_written(tmp_path, tilted_chunk, mode: str) -> None:
    tp = slice_chunk(tilted_chunk, SlicerConfig(mode=mode))
    out = preview_layers(tp, tmp_path / "p" / "layers_2.png", title="chunk 2", bead_width=0.01)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_preview_of_nothing_is_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match="no extruding layer"):
        preview_layers(Toolpath.empty(), tmp_path / "x.png")
