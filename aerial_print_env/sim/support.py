"""Support of fresh material: each bead settles under gravity onto what is below it.

The model. The site's ground plane is cut into square cells (a sixth of a bead width); each cell
keeps up to ``SLOTS`` vertical intervals of material ``[lo, hi]`` (merged when they touch). A bead
laid with its nozzle tip at height z occupies ``[z - h, z]`` (h: the layer height; the nozzle
sits on the layer's top, as in the slicer) over a disc of 0.56 bead widths radius (so that a
line of beads half a width apart fills a strip one bead wide); the disc of the bead width is its
*footprint*. A
footprint cell *supports* the bead when it holds material that begins below the bead's bottom
and reaches to within ``tolerance * h`` of it (the ground, z = 0, supports every cell). The bead
is supported when at least ``min_fraction`` of its footprint cells support it; it then sags onto
that material (its ``drop``, the gap it closes, is at most the tolerance) and fills its footprint
from there up to z. Otherwise it is *unsupported*: it falls onto the highest material below it
in its footprint and lies there, spread over its footprint (its volume over the footprint's
area thick), so whatever is printed over it next has no
support either (an overhang printed over nothing stays unsupported, layer after layer).

Layers that are not horizontal (an arm following a tilted tool axis d): a bead not held from
straight below is also held by the layer before it, which lies one layer height back along d: by
the same rule applied to the footprint at p - h d, with material reaching the height of that
point (the nozzle presses the bead onto that layer). A bead held by neither still falls straight
down, under gravity, in its own column.

What it does not model: material flowing sideways, bridging by surface tension, curing time,
and material leaving the mapped area (beyond the part's bounding box plus a margin only the
ground supports, and nothing is recorded there). Material laid beside an existing bead at the
same height does not support it: only material that starts below a bead's bottom does, so a
line drawn in the air is unsupported bead after bead. With the default minimum fraction of 0.25
the steepest overhang that prints is about 48° from the vertical for 10 mm beads on 6 mm layers.

Cost: one compiled pass per step over the new beads, ~13 cells and ``SLOTS`` intervals each. The
map is sparse: cells are kept in tiles of ``TILE`` x ``TILE``, allocated from a compact pool the
first time material lands in them (a table per tile says where), so that memory, and the page
faults of first touching it, follow the area printed rather than the site's (a dense map of a 10 m
ring is 230 MB, touched bit by bit over the whole print).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

CELLS_PER_WIDTH = 6  # cells across a bead width
OCCUPY_RADIUS = 0.56  # radius of the disc a bead fills, in bead widths (the support disc is 0.5)
SLOTS = 4  # material intervals kept per cell; more are merged (the gap between the closest two filled)
MAX_CELLS = 16_000_000  # the cell size grows for very large sites (the resolution the map has always had)
TILE = 8  # cells per tile side: the unit the sparse map allocates
_T = TILE


@njit(cache=True, nogil=True, inline="always")  # inlined: a call per cell cost more than its work
def _tile(tiles, used, i, j):
    """The pool index of the tile holding cell (i, j), allocated (empty) if it has none; the caller
    has reserved room in the pool (:meth:`SupportMap._reserve`)."""
    t = tiles[i // _T, j // _T]
    if t < 0:
        t = used[0]
        used[0] = t + 1
        tiles[i // _T, j // _T] = t
    return t


@njit(cache=True, nogil=True, inline="always")  # inlined: a call per cell cost more than its work
def _insert(lo, hi, count, tiles, used, ci, cj, a, b, join):
    """Add material [a, b] to cell (ci, cj) of the map, allocating its tile if it has none."""
    t = _tile(tiles, used, ci, cj)
    _insert_cell(lo[t], hi[t], count[t], ci % _T, cj % _T, a, b, join)


@njit(cache=True, nogil=True, inline="always")  # inlined: a call per cell cost more than its work
def _insert_cell(lo, hi, count, i, j, a, b, join):
    """Add material [a, b] to cell (i, j) of a tile, merging every interval it touches (within ``join``)."""
    k = 0
    while k < count[i, j]:
        if a <= hi[i, j, k] + join and b >= lo[i, j, k] - join:
            a = min(a, lo[i, j, k])
            b = max(b, hi[i, j, k])
            last = count[i, j] - 1
            lo[i, j, k], hi[i, j, k] = lo[i, j, last], hi[i, j, last]
            count[i, j] = last
        else:
            k += 1
    if count[i, j] == lo.shape[2]:  # full: merge the two intervals with the smallest gap between them
        best, bk, bm = np.inf, 0, 1
        for k in range(count[i, j]):
            for m in range(count[i, j]):
                if k != m and lo[i, j, m] >= hi[i, j, k]:
                    gap = lo[i, j, m] - hi[i, j, k]
                    if gap < best:
                        best, bk, bm = gap, k, m
        lo[i, j, bk] = min(lo[i, j, bk], lo[i, j, bm])
        hi[i, j, bk] = max(hi[i, j, bk], hi[i, j, bm])
        last = count[i, j] - 1
        lo[i, j, bm], hi[i, j, bm] = lo[i, j, last], hi[i, j, last]
        count[i, j] = last
    c = count[i, j]
    lo[i, j, c], hi[i, j, c] = a, b
    count[i, j] = c + 1


@njit(cache=True, nogil=True, inline="always")  # inlined: a call per cell cost more than its work
def _top_below(lo, hi, count, tiles, nx, ny, i, j, bottom, below):
    """The top of the material of cell (i, j) (of the ``nx`` x ``ny`` map) that starts ``below``
    under ``bottom``, capped at ``bottom`` (the ground, z = 0, everywhere; off the map only the ground)."""
    top = 0.0 if bottom >= 0.0 else bottom
    if 0 <= i < nx and 0 <= j < ny:
        t = tiles[i // _T, j // _T]
        if t >= 0:
            a, b = i % _T, j % _T
            for k in range(count[t, a, b]):
                if lo[t, a, b, k] < bottom - below:
                    top = max(top, min(hi[t, a, b, k], bottom))
    return top


@njit(cache=True, nogil=True)
def settle_beads(lo, hi, count, tiles, used, nx, ny, x0, y0, cell, query, occupy, centres, volume, axis, height,
                 tol, min_fraction, force, drop, unsupported):
    """Settle the beads ``centres`` (M, 3) of ``volume`` (M,) in order (see the module docstring)
    into the ``nx`` x ``ny`` map ``lo``/``hi``/``count`` (the tile pool; ``tiles``: each tile's pool
    index, -1: none yet; ``used``: the pool's tiles in use, [1]); ``query`` and ``occupy`` are the cell offsets of the
    footprint that must support a bead and of the one it fills; ``axis`` (M, 3) each bead's layer
    normal (the planned tool axis), along which the layer below it lies. Their fall goes into ``drop``
    (M,) and the unsupported flag into ``unsupported`` (M,). With ``force`` every bead counts as
    supported (a part printed before)."""
    below = 0.25 * height  # material must start this far below the bead's bottom to hold it up
    join = 1e-6
    area = occupy.shape[0] * cell * cell
    for b in range(centres.shape[0]):
        cx, cy, z = centres[b, 0], centres[b, 1], centres[b, 2]
        if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(z)):
            drop[b], unsupported[b] = 0.0, True
            continue
        ci = int(math.floor((cx - x0) / cell))
        cj = int(math.floor((cy - y0) / cell))
        bottom = z - height
        # straight below: material under the bead's own footprint that reaches its bottom
        n_sup = 0
        best = -np.inf
        land = 0.0
        for f in range(query.shape[0]):
            top = _top_below(lo, hi, count, tiles, nx, ny, ci + query[f, 0], cj + query[f, 1], bottom, below)
            land = max(land, top)
            if top >= bottom - tol * height:
                n_sup += 1
                best = max(best, top)
        ok = force or n_sup >= min_fraction * query.shape[0]
        sag = max(bottom - best, 0.0) if best > -np.inf else 0.0
        ax, ay, az = axis[b, 0], axis[b, 1], axis[b, 2]
        if not ok and not (ax == 0.0 and ay == 0.0):
            # or, with layers along a tilted tool axis d, the layer before it: one layer height back
            # along d, its footprint at p - h d holding material up to that point's height
            qi = int(math.floor((cx - height * ax - x0) / cell))
            qj = int(math.floor((cy - height * ay - y0) / cell))
            q_bottom = z - height * az
            n_sup = 0
            best = -np.inf
            for f in range(query.shape[0]):
                top = _top_below(lo, hi, count, tiles, nx, ny, qi + query[f, 0], qj + query[f, 1], q_bottom, below)
                if top >= q_bottom - tol * height:
                    n_sup += 1
                    best = max(best, top)
            ok = n_sup >= min_fraction * query.shape[0]
            sag = max(q_bottom - best, 0.0) if best > -np.inf else 0.0
        if ok:
            drop[b] = sag
            unsupported[b] = False
        else:
            drop[b] = bottom - land
            unsupported[b] = True
        thick = volume[b] / area
        for f in range(occupy.shape[0]):
            i, j = ci + occupy[f, 0], cj + occupy[f, 1]
            if not (0 <= i < nx and 0 <= j < ny):
                continue
            top = _top_below(lo, hi, count, tiles, nx, ny, i, j, bottom, below)
            if ok:  # sags onto its support where there is some, hangs from its own bottom elsewhere
                a = top if top >= bottom - tol * height else bottom
                _insert(lo, hi, count, tiles, used, i, j, min(a, bottom), z, join)
            else:  # falls: lies on whatever is below, spread over its footprint
                _insert(lo, hi, count, tiles, used, i, j, top, top + thick, join)


@njit(cache=True, nogil=True)
def part_extent(x0, y0, cell, occupy, centres, height, low, high, tiles):
    """The column each cell of a part printed before (beads ``centres`` (M, 3)) holds, into
    ``low``/``high`` (scratch (nx, ny), +inf/-inf on entry); returns how many tiles it needs that the
    map has not allocated yet."""
    nx, ny = low.shape[0], low.shape[1]
    for b in range(centres.shape[0]):
        ci = int(math.floor((centres[b, 0] - x0) / cell))
        cj = int(math.floor((centres[b, 1] - y0) / cell))
        z = centres[b, 2]
        for f in range(occupy.shape[0]):
            i, j = ci + occupy[f, 0], cj + occupy[f, 1]
            if 0 <= i < nx and 0 <= j < ny:
                low[i, j] = min(low[i, j], z - height)
                high[i, j] = max(high[i, j], z)
    need = np.zeros(tiles.shape, np.bool_)
    for i in range(nx):
        for j in range(ny):
            if high[i, j] > low[i, j] and tiles[i // _T, j // _T] < 0:
                need[i // _T, j // _T] = True
    return np.count_nonzero(need)


@njit(cache=True, nogil=True)
def fill_part(lo, hi, count, tiles, used, low, high):
    """Lay the columns ``low``/``high`` of :func:`part_extent` into the map, one interval per cell,
    and clear them back to +inf/-inf (the pool has room for the tiles they need)."""
    nx, ny = low.shape[0], low.shape[1]
    for i in range(nx):
        for j in range(ny):
            if high[i, j] > low[i, j]:
                _insert(lo, hi, count, tiles, used, i, j, low[i, j], high[i, j], 1e-6)
                low[i, j], high[i, j] = np.inf, -np.inf


def footprint(radius: float, cell: float) -> np.ndarray:
    """Cell offsets (F, 2) whose centres lie within ``radius`` of a cell's centre."""
    r = max(int(math.ceil(radius / cell)), 0)
    di, dj = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
    keep = np.hypot(di, dj) * cell <= radius + 1e-9
    return np.stack([di[keep], dj[keep]], axis=1).astype(np.int64)


_UP = np.zeros((0, 3))


def _up(m: int) -> np.ndarray:
    """``m`` layer normals +z (M, 3), planar layers: rows of one block grown as needed, so a step's
    few beads cost no new array (the settling kernel only reads them; left writeable, as a
    read-only array would compile the kernel a second time)."""
    global _UP
    if len(_UP) < m:
        up = np.zeros((max(m, 2 * len(_UP), 64), 3))
        up[:, 2] = 1.0
        _UP = up
    return _UP[:m]


class SupportMap:
    """The material on the site as intervals per ground cell; settles new beads (module docstring)."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, bead_width: float, layer_height: float,
                 tolerance: float = 0.5, min_fraction: float = 0.25) -> None:
        if not (bead_width > 0 and layer_height > 0):
            raise ValueError(f"bead width and layer height must be > 0, got {bead_width!r}, {layer_height!r}")
        if not (tolerance > 0 and 0 < min_fraction <= 1):
            raise ValueError(f"support tolerance must be > 0 and min_fraction in (0, 1], got {tolerance!r},"
                             f" {min_fraction!r}")
        margin = bead_width
        lo = np.asarray(lo, float)[:2] - margin
        hi = np.asarray(hi, float)[:2] + margin
        cell = bead_width / CELLS_PER_WIDTH
        span = np.maximum(hi - lo, cell)
        while np.prod(np.ceil(span / cell)) > MAX_CELLS:
            cell *= 1.5
        self.x0, self.y0 = float(lo[0]), float(lo[1])
        self.cell = float(cell)
        self.shape = tuple(int(v) for v in np.ceil(span / cell))
        self.height = float(layer_height)
        self.tolerance = float(tolerance)
        self.min_fraction = float(min_fraction)
        self.query = footprint(0.5 * bead_width, self.cell)
        # the strip of a line of beads spaced half a width apart is w wide: discs of 0.56 w cover it
        self.occupy = footprint(OCCUPY_RADIUS * bead_width, self.cell)
        # the sparse map: a tile table, and the pool of tiles (intervals lo/hi and their count per cell)
        self.tiles = np.full((-(-self.shape[0] // TILE), -(-self.shape[1] // TILE)), -1, dtype=np.int32)
        self.used = np.zeros(1, dtype=np.int64)  # tiles of the pool in use (a kernel allocates)
        self._pool(64)
        # a bead fills at most this many tiles it may be the first to reach
        span = 2 * int(np.abs(self.occupy).max(initial=0)) + 1
        self._tiles_per_bead = (-(-span // TILE) + 1) ** 2
        self._low: np.ndarray | None = None  # scratch of fill()
        self._high: np.ndarray | None = None

    def _pool(self, capacity: int) -> None:
        """(Re)allocate the tile pool for ``capacity`` tiles, keeping the tiles in use."""
        lo = np.zeros((capacity, TILE, TILE, SLOTS), dtype=np.float32)
        hi = np.zeros((capacity, TILE, TILE, SLOTS), dtype=np.float32)
        count = np.zeros((capacity, TILE, TILE), dtype=np.int8)
        k = int(self.used[0])
        if k:
            lo[:k], hi[:k], count[:k] = self.lo[:k], self.hi[:k], self.count[:k]
        self.lo, self.hi, self.count = lo, hi, count

    def _reserve(self, tiles: int) -> None:
        """Room in the pool for ``tiles`` more tiles (it doubles when it must grow)."""
        need = int(self.used[0]) + tiles
        if need > len(self.count):
            self._pool(max(need, 2 * len(self.count)))

    @property
    def tiles_used(self) -> int:
        """Tiles of the map holding material (each ``TILE`` x ``TILE`` cells)."""
        return int(self.used[0])

    def reset(self) -> None:
        """No material on the site (the ground remains)."""
        self.count[: int(self.used[0])] = 0
        self.tiles[:] = -1
        self.used[0] = 0

    def fill(self, centres: np.ndarray) -> None:
        """Lay a part printed before (beads (M, 3)) as held up, at once: each cell it covers holds one
        interval of material from its lowest to its highest bead there (a column model of that part:
        a void below its bottom stays a void, one inside it is filled). Thousands of times faster
        than settling the beads one by one, for the part an episode starts on."""
        centres = np.ascontiguousarray(np.asarray(centres, dtype=np.float64).reshape(-1, 3))
        if not len(centres):
            return
        if self._low is None:
            self._low = np.full(self.shape, np.inf)
            self._high = np.full(self.shape, -np.inf)
        need = part_extent(self.x0, self.y0, self.cell, self.occupy, centres, self.height, self._low, self._high,
                           self.tiles)
        self._reserve(int(need))
        fill_part(self.lo, self.hi, self.count, self.tiles, self.used, self._low, self._high)

    def settle(self, centres: np.ndarray, volume: np.ndarray, force: bool = False,
               axis: np.ndarray | None = None, out: tuple[np.ndarray, np.ndarray] | None = None,
               ) -> tuple[np.ndarray, np.ndarray]:
        """Settle beads (M, 3) of ``volume`` (M,) m^3 in order; their fall (M,), m, and whether each
        is unsupported (M,) (into ``out``, contiguous float64 and bool (M,), if given). ``axis``
        (M, 3): each bead's layer normal, the planned tool axis (None: +z, planar layers); the layer
        that holds a bead lies one layer height back along it."""
        centres = np.ascontiguousarray(np.asarray(centres, dtype=np.float64).reshape(-1, 3))
        m = len(centres)
        volume = np.asarray(volume, dtype=np.float64)
        if volume.shape != (m,) or not volume.flags.c_contiguous:  # a scalar or a strided block
            volume = np.ascontiguousarray(np.broadcast_to(volume, (m,)))
        axis = _up(m) if axis is None else np.ascontiguousarray(np.asarray(axis, dtype=np.float64).reshape(-1, 3))
        drop, unsupported = (np.zeros(m), np.zeros(m, dtype=np.bool_)) if out is None else out
        if m:
            self._reserve(self._tiles_per_bead * m)
            nx, ny = self.shape
            settle_beads(self.lo, self.hi, self.count, self.tiles, self.used, nx, ny, self.x0, self.y0, self.cell,
                         self.query, self.occupy, centres, volume, axis, self.height, self.tolerance, self.min_fraction,
                         bool(force), drop, unsupported)
        return drop, unsupported
