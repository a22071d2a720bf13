"""Settings of the chunker's beam search (the paper's Section III)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schema import bounded, choice


@dataclass(frozen=True)
class SearchConfig:
    """Beam widths, sampling of the cut planes, cost and stopping bounds."""

    phi_conn_deg: float = bounded(45.0, lo=0.0, hi=90.0, hi_open=True,
                                  doc="connectivity limit on the cut normal's angle to +z, degrees")
    n_normals: int = bounded(25, lo=1, hi=5000, doc="M: number of sampled cut normals")
    offsets_per_normal: int = bounded(8, lo=1, hi=10000, doc="planes kept per normal after thinning")
    offset_tolerance: float = bounded(1e-4, lo=0.0, doc="projections closer than this are one offset, m")
    cuts_per_extension: int = bounded(24, lo=1, hi=10000,
                                      doc="candidates actually cut per tree, after ranking by the volume sweep")
    w_inner: int = bounded(2, lo=1, hi=1000, doc="best extensions kept per tree")
    w_outer: int = bounded(3, lo=1, hi=1000, doc="best trees kept per round")
    max_rounds: int = bounded(500, lo=1, hi=100000, doc="each round adds one cut to every open tree")
    time_limit_s: float = bounded(120.0, lo=0.0, lo_open=True)
    cost: str = choice("lookahead", ("lookahead", "cv"))
    weight_chunks: float = bounded(0.0, lo=0.0, doc="weight of the number of chunks in the cost")
    weight_cut_area: float = bounded(0.0, lo=0.0, doc="weight of the total cut area (m^2) in the cost")
    weight_concurrency: float = bounded(0.0, lo=0.0,
                                        doc="weight of the schedule-aware term: 1 - (leaves printable at once"
                                            " given the separation) / (expected chunks); 0: off")
    concurrency_scope: str = choice("all", ("all", "ground"),
                                    doc="which leaves the concurrency term counts: all, or those on the ground")
    separation_m: float = bounded(0.0, lo=0.0,
                                  doc="separation D the concurrency term uses, m; 0: derived from the fleet"
                                      " as the scheduler does")
    material_factor: float = bounded(1.0, lo=0.0, lo_open=True, doc="material needed per m^3 of chunk")
    max_chunk_volume_l: float = bounded(0.0, lo=0.0,
                                        doc="largest chunk's material, litres: the chunker keeps cutting until"
                                            " every chunk is at most this, so a UAV may print several;"
                                            " 0: a UAV's tank")
    min_piece_volume: float = bounded(1e-9, lo=0.0, doc="pieces below this volume are dropped as slivers, m^3")
    target_offsets: bool = True
    tie_tolerance: float = bounded(1e-4, lo=0.0, doc="candidates whose costs differ by less are ranked by cut area")
    seed: int = bounded(0, lo=0)

    @property
    def max_chunk_material_m3(self) -> float | None:
        """The chunk size bound in m^3 of material, or None when only the tanks bound it."""
        return self.max_chunk_volume_l * 1e-3 if self.max_chunk_volume_l > 0 else None

    def phi_max(self, phi_extr: float) -> float:
        """Effective cut-slope limit: both constraints must hold, so the smaller one (radians)."""
        return min(math.radians(self.phi_conn_deg), phi_extr)
