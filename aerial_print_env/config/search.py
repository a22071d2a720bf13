"""Settings of the chunker's beam search (the paper's Section III).

The search is bounded by work, not by time, so that its result never depends on the machine's
speed: ``max_rounds`` (cuts per tree) and ``max_evaluations`` (cuts made with manifold3d). A
wall-clock bound ``time_limit_s`` is available as an explicit opt-in only (0, the default, is off);
with it set, a slower or busier machine may return a different plan or none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schema import bounded, choice, validate


@dataclass(frozen=True)
class SearchConfig:
    """Beam widths, sampling of the cut planes, cost and stopping bounds."""

    phi_conn_deg: float = bounded(45.0, lo=0.0, hi=90.0, hi_open=True,
                                  doc="connectivity limit on the cut normal's angle to +z, degrees")
    n_normals: int = bounded(25, lo=1, hi=5000, doc="M: number of sampled cut normals")
    offsets_per_normal: int = bounded(8, lo=1, hi=10000,
                                      doc="planes kept per normal after thinning (cost 'paper': every vertex"
                                          " projection, unthinned)")
    offset_tolerance: float = bounded(1e-4, lo=0.0, doc="projections closer than this are one offset, m")
    cuts_per_extension: int = bounded(24, lo=1, hi=10000,
                                      doc="candidates actually cut per tree, after ranking by the volume sweep")
    w_inner: int = bounded(2, lo=1, hi=1000, doc="best extensions kept per tree")
    w_outer: int = bounded(3, lo=1, hi=1000, doc="best trees kept per round")
    max_rounds: int = bounded(500, lo=1, hi=100000, doc="each round adds one cut to every open tree")
    max_evaluations: int = bounded(20000, lo=1, hi=10**9,
                                   doc="work bound: cuts made with manifold3d (each evaluates one candidate"
                                       " tree exactly) per chunk count tried; the search fails past it")
    time_limit_s: float = bounded(0.0, lo=0.0,
                                  doc="opt-in wall-clock bound on the whole search, s; 0: off (the default)."
                                      " With it on, the plan depends on the machine's speed")
    cost: str = choice("lookahead", ("lookahead", "cv", "paper"),
                       doc="lookahead: the look-ahead deviation from V / K (default); cv: plain CV with this"
                           " search's candidates and pruning; paper: the paper's search as written (plain CV,"
                           " every vertex projection an offset, no thinning or pruning, stop when every tree"
                           " of the beam is feasible)")
    extra_chunk_counts: int = bounded(2, lo=0, hi=64,
                                      doc="lookahead: besides the fewest chunk count K, also aim at up to this"
                                          " many larger counts the fleet's tanks allow, while the best"
                                          " finished tree has more chunks than aimed at and CV >"
                                          " count_cv_goal; the best finished tree is kept; 0: K only")
    count_cv_goal: float = bounded(1e-3, lo=0.0,
                                   doc="a finished tree with CV at most this ends the trial of further"
                                       " chunk counts")
    balance_iterations: int = bounded(8, lo=0, hi=1000,
                                      doc="lookahead: when a finished tree's CV is above count_cv_goal, slide each"
                                          " cut along its normal to even out the chunks (same normals, as many"
                                          " pieces on each side), trying at most this many offsets per cut; 0: off")
    weight_chunks: float = bounded(0.0, lo=0.0, doc="weight of the number of chunks in the cost")
    weight_cut_area: float = bounded(0.0, lo=0.0, doc="weight of the total cut area (m^2) in the cost")
    weight_concurrency: float = bounded(0.0, lo=0.0,
                                        doc="weight of the schedule-aware term: 1 - (leaves printable at once"
                                            " given the separation) / (expected chunks); 0: off")
    weight_overhang: float = bounded(0.0, lo=0.0,
                                     doc="weight of the multi-DoF overhang term: the leaves' least unsupported"
                                         " overhang area over the slicer's auto-mode build directions (vertical,"
                                         " base normal, cones up to the tilt limit), cut and ground faces counted"
                                         " as supported, as a share of the mesh's surface area; 0: off")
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
    target_offsets: bool = bounded(True, doc="lookahead: also sweep offsets aimed at the volumes that split a"
                                              " leaf into target chunks (besides the thinned projections)")
    tie_tolerance: float = bounded(1e-4, lo=0.0, doc="candidates whose costs differ by less are ranked by cut area")
    seed: int = bounded(0, lo=0, doc="azimuth phase of the sampled normals; 0: none (reproducible per seed)")

    def __post_init__(self) -> None:
        validate(self, "search.")

    @property
    def max_chunk_material_m3(self) -> float | None:
        """The chunk size bound in m^3 of material, or None when only the tanks bound it."""
        return self.max_chunk_volume_l * 1e-3 if self.max_chunk_volume_l > 0 else None

    def phi_max(self, phi_extr: float) -> float:
        """Effective cut-slope limit: both constraints must hold, so the smaller one (radians)."""
        return min(math.radians(self.phi_conn_deg), phi_extr)
