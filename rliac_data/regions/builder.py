"""Regions of an occupancy grid: proto-regions split by walls, grown view by view (PAPER.md 6).

The grid is cut into square proto-regions of ``proto_size_m`` (5 m) aligned on
the grid origin. Each view brings the set V of visible free cells; inside every
proto-region P that V overlaps, each connected component C of V∩P (walls and
unseen cells split it) is compared with the regions of P that it *meets*
(overlaps or touches with a shared cell edge):

- none: C becomes a new region;
- one: that region is extended with C;
- two or more: they are merged with C into a new region (the old ids vanish).

One view of every free cell gives the static cut: the connected parts of the
free floor within each proto-region (what the generator uses for the office).
Regions of 4-adjacent proto-regions that share a border are joined
(:func:`join_borders`), longest border first, each region keeping at most one
neighbour per direction (``up`` = +y = next row, ``right`` = +x = next column).
Used by the generator (``rliac_data.synth``) and the exploration benchmark
(``rliac_eval.exploration``); scipy is imported on first use.
"""

from __future__ import annotations

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.grid import OccupancyGrid
from rliac_data.regions.layout import EdgeSet

#: Cells whose occupancy is below this value (percent) count as free.
FREE_THRESHOLD = 50

#: 4-connectivity: cells touch through a shared edge (scipy's generate_binary_structure(2, 1)).
_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
#: Rays cast across the width of a depth image (640 px at a stride of 4 px): the ray fan
#: keeps one angular density whatever the resolution, so a low-resolution view is not
#: left as sparse lines of cells that fall apart into many regions.
RAY_COLUMNS = 160


def ray_stride_px(width_px: int) -> int:
    """Depth pixels between two cast rays so that about :data:`RAY_COLUMNS` span the width.

    640 px -> 4 px (the Kinect's full resolution), 320 px -> 2 px, 160 px or less -> 1 px.
    """
    return max(1, round(width_px / RAY_COLUMNS))


def free_cells(grid: OccupancyGrid) -> np.ndarray:
    """HxW boolean mask of the known free cells of ``grid``."""
    return (grid.data >= 0) & (grid.data < FREE_THRESHOLD)


class RegionBuilder:
    """Builds regions incrementally from views, as the robot explores.

    Args:
        grid: the occupancy grid (its free cells bound every view).
        proto_size_m: edge of the square proto-regions (m).

    Attributes:
        labels_: HxW int32 region id per cell, -1 where no region.
        proto_cells: edge of a proto-region (cells).
    """

    def __init__(self, grid: OccupancyGrid, proto_size_m: float = 5.0) -> None:
        if proto_size_m <= 0:
            msg = f"Expected a positive proto-region size, but got {proto_size_m} m"
            raise DatasetError(msg)
        self.grid = grid
        self.proto_size_m = proto_size_m
        self.proto_cells = max(1, round(proto_size_m / grid.resolution_m))
        self.labels_ = np.full(grid.data.shape, -1, dtype=np.int32)
        self._next_id = 0
        self._free = free_cells(grid)

    @property
    def region_ids(self) -> tuple[int, ...]:
        """Ids of the non-empty regions, ascending."""
        ids = np.unique(self.labels_)
        return tuple(int(i) for i in ids[ids >= 0])

    def proto_of(self, rc: np.ndarray) -> np.ndarray:
        """Nx2 (proto row, proto col) of Nx2 (row, col) cells."""
        return np.atleast_2d(rc) // self.proto_cells

    def update(self, visible: np.ndarray) -> None:
        """Add one view.

        Args:
            visible: HxW boolean mask of the cells seen by the view; only the
                free cells of the grid among them are used.
        """
        if visible.shape != self.labels_.shape:
            msg = f"Expected a visibility mask of shape {self.labels_.shape}, got {visible.shape}"
            raise DatasetError(msg)
        v = visible.astype(bool) & self._free
        rows, cols = np.nonzero(v)
        if rows.size == 0:
            return
        p = self.proto_cells
        per_row = -(-v.shape[1] // p)  # proto-regions per row of the grid
        for key in np.unique((rows // p) * per_row + cols // p):  # row-major proto order
            pr, pc = divmod(int(key), per_row)
            window = (slice(pr * p, (pr + 1) * p), slice(pc * p, (pc + 1) * p))
            self._update_proto(v[window], self.labels_[window])

    def _update_proto(self, v: np.ndarray, labels: np.ndarray) -> None:
        """Apply the create / extend / merge rules inside one proto-region (in place)."""
        from scipy import ndimage

        components, count = ndimage.label(v, structure=_CROSS)
        if not (labels >= 0).any():  # nothing to meet: every component is a new region
            labels[components > 0] = components[components > 0] - 1 + self._next_id
            self._next_id += count
            return
        for k in range(1, count + 1):
            comp = components == k
            near = ndimage.binary_dilation(comp, structure=_CROSS)
            met = np.unique(labels[near & (labels >= 0)])
            if met.size == 1:
                labels[comp] = met[0]
                continue
            new_id = self._next_id
            self._next_id += 1
            if met.size > 1:
                labels[np.isin(labels, met)] = new_id
            labels[comp] = new_id


def border_candidates(labels: np.ndarray, proto_cells: int) -> list[tuple[int, int, str, int]]:
    """Pairs of regions of 4-adjacent proto-regions that share a border.

    Args:
        labels: HxW int region id per cell, -1 where none (row = +y, col = +x).
        proto_cells: edge of a proto-region (cells).

    Returns:
        (a, b, direction of b from a, shared border in cells), a below or left
        of b, longest border first, then by ids.
    """
    candidates: list[tuple[int, int, str, int]] = []
    for axis, direction in ((1, "right"), (0, "up")):
        a = labels[:, :-1] if axis == 1 else labels[:-1, :]
        b = labels[:, 1:] if axis == 1 else labels[1:, :]
        index = np.arange(labels.shape[axis] - 1)
        crosses = (index + 1) % proto_cells == 0
        crosses = crosses[None, :] if axis == 1 else crosses[:, None]
        ok = (a >= 0) & (b >= 0) & (a != b) & crosses
        if not ok.any():
            continue
        pairs, border = np.unique(np.stack([a[ok], b[ok]], axis=1), axis=0, return_counts=True)
        candidates += [
            (int(x), int(y), direction, int(n)) for (x, y), n in zip(pairs, border, strict=True)
        ]
    candidates.sort(key=lambda c: (-c[3], c[0], c[1]))
    return candidates


def free_space_candidates(
    labels: np.ndarray, free: np.ndarray, proto_cells: int
) -> list[tuple[int, int, str | None, int]]:
    """Pairs of regions joined through the grid's free space, proto-region by proto-region.

    Regions only hold the cells the views saw; the grid knows more of the
    floor. For every two 4-adjacent proto-regions P (below or left) and Q,
    the free cells of P ∪ Q are cut into 4-connected components, and a
    region of P and a region of Q lying in one component are joined
    (direction ``up`` or ``right``, the passage's width = the component's
    free cells along the P|Q border). Then, within each proto-region, two
    regions lying in one component of its free cells are joined too (they
    would have merged had a view seen the cells between them; direction
    None: left to the centroids, width 0).

    Args:
        labels: HxW int region id per cell, -1 where none (row = +y, col = +x).
        free: HxW boolean mask of the grid's free cells.
        proto_cells: edge of a proto-region (cells).

    Returns:
        (a, b, direction of b from a or None, width), the pairs of adjacent
        proto-regions first, widest first, then by ids.
    """
    from scipy import ndimage

    if free.shape != labels.shape:
        msg = f"Expected a free-cell mask of shape {labels.shape}, got {free.shape}"
        raise DatasetError(msg)
    p = proto_cells
    rows = -(-labels.shape[0] // p)
    cols = -(-labels.shape[1] // p)
    has = np.zeros((rows, cols), dtype=bool)
    rr, cc = np.nonzero(labels >= 0)
    has[rr // p, cc // p] = True
    found: dict[tuple[int, int, str], int] = {}
    inside: set[tuple[int, int]] = set()
    for pr, pc in zip(*np.nonzero(has), strict=True):
        window = (slice(pr * p, (pr + 1) * p), slice(pc * p, (pc + 1) * p))
        comp, _ = ndimage.label(free[window], structure=_CROSS)
        lab = labels[window]
        sel = (lab >= 0) & (comp > 0)
        pairs = np.unique(np.stack([comp[sel], lab[sel]], axis=1), axis=0)
        for k in np.unique(pairs[:, 0]):
            ids = pairs[pairs[:, 0] == k, 1]
            inside.update((int(a), int(b)) for i, a in enumerate(ids) for b in ids[i + 1 :])
        for direction, (dr, dc) in (("right", (0, 1)), ("up", (1, 0))):
            qr, qc = pr + dr, pc + dc
            if qr >= rows or qc >= cols or not has[qr, qc]:
                continue
            window = (slice(pr * p, (qr + 1) * p), slice(pc * p, (qc + 1) * p))
            comp, count = ndimage.label(free[window], structure=_CROSS)
            lab = labels[window]
            # The border between P and Q: row p-1 | p (up) or column p-1 | p (right).
            lo, hi = (
                (comp[p - 1, :], comp[p, :]) if direction == "up" else (comp[:, p - 1], comp[:, p])
            )
            width = np.bincount(lo[(lo > 0) & (lo == hi)], minlength=count + 1)
            width[0] = 0
            in_p = np.zeros(lab.shape, dtype=bool)
            in_p[
                (slice(0, p), slice(None)) if direction == "up" else (slice(None), slice(0, p))
            ] = True
            sel = (lab >= 0) & (width[comp] > 0)  # region cells of a component that crosses
            below = np.unique(np.stack([comp[sel & in_p], lab[sel & in_p]], axis=1), axis=0)
            above = np.unique(np.stack([comp[sel & ~in_p], lab[sel & ~in_p]], axis=1), axis=0)
            for k, a in below:
                for b in above[above[:, 0] == k, 1]:
                    key = (int(a), int(b), direction)
                    found[key] = max(found.get(key, 0), int(width[k]))
    out: list[tuple[int, int, str | None, int]] = [(a, b, d, w) for (a, b, d), w in found.items()]
    out.sort(key=lambda c: (-c[3], c[0], c[1]))
    return out + [(a, b, None, 0) for a, b in sorted(inside)]


def join_borders(
    edges: EdgeSet, labels: np.ndarray, proto_cells: int
) -> list[tuple[int, int, str, int]]:
    """Join the regions of 4-adjacent proto-regions that share a border (PAPER.md 6).

    Greedy over :func:`border_candidates`, longest border first: a pair is
    joined when neither region has a neighbour in that direction yet (so
    where several regions compete for one direction the longest border wins).

    Args:
        edges: the edges so far (every id of ``labels`` must be one of its regions).
        labels: HxW int region id per cell, -1 where none.
        proto_cells: edge of a proto-region (cells).

    Returns:
        The candidates joined, in the order they were joined.
    """
    return [c for c in border_candidates(labels, proto_cells) if edges.add(c[0], c[1], c[2])]


def cell_centroids(
    labels: np.ndarray, grid: OccupancyGrid
) -> tuple[dict[int, tuple[float, float]], dict[int, int]]:
    """(centroid, cell count) of every region: the mean of its cell centres (m, map frame)."""
    ids = np.unique(labels)
    ids = ids[ids >= 0]
    if ids.size == 0:
        return {}, {}
    rows, cols = np.nonzero(labels >= 0)
    slot = np.searchsorted(ids, labels[rows, cols])
    centres = grid.cell_to_world(np.stack([rows, cols], axis=1))
    counts = np.bincount(slot, minlength=ids.size)
    sums_x = np.bincount(slot, weights=centres[:, 0], minlength=ids.size)
    sums_y = np.bincount(slot, weights=centres[:, 1], minlength=ids.size)
    centroids = {
        int(r): (float(sums_x[i] / counts[i]), float(sums_y[i] / counts[i]))
        for i, r in enumerate(ids)
    }
    return centroids, {int(r): int(counts[i]) for i, r in enumerate(ids)}


def regions_at(labels: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Region of each Nx2 (row, col) cell: the one under it, else the one of the nearest region cell.

    Nearest is Euclidean in cells; cells outside the grid are first moved to
    its border.

    Raises:
        DatasetError: ``labels`` holds no region.
    """
    if not (labels >= 0).any():
        msg = "Expected at least one region cell to assign cells to, but the labels hold none"
        raise DatasetError(msg)
    from scipy import ndimage

    _, (near_r, near_c) = ndimage.distance_transform_edt(labels < 0, return_indices=True)
    rc = np.atleast_2d(np.asarray(cells, dtype=np.int64))
    r = np.clip(rc[:, 0], 0, labels.shape[0] - 1)
    c = np.clip(rc[:, 1], 0, labels.shape[1] - 1)
    return labels[near_r[r, c], near_c[r, c]].astype(np.int64)


def relabel(labels: np.ndarray, mapping: dict[int, int]) -> np.ndarray:
    """``labels`` with region ids renamed by ``mapping``; ids it lacks become -1 (no region)."""
    top = max(int(labels.max(initial=-1)), *mapping, -1)
    lut = np.full(top + 2, -1, dtype=np.int64)  # lut[-1] (no region) stays -1
    for old, new in mapping.items():
        lut[old] = new
    return lut[labels]


def footprint_cells(grid: OccupancyGrid, xy_m: np.ndarray, radius_m: float) -> np.ndarray:
    """HxW mask of the free cells within ``radius_m`` of a map point reachable from it.

    A given footprint stands in for the field of view where no depth is at
    hand; cells behind walls are excluded by keeping the free component that
    holds the point.
    """
    rc = grid.world_to_cell(np.asarray(xy_m, dtype=np.float64).reshape(1, 2))[0]
    rr, cc = np.mgrid[0 : grid.height, 0 : grid.width]
    near = (rr - rc[0]) ** 2 + (cc - rc[1]) ** 2 <= (radius_m / grid.resolution_m) ** 2
    disc = near & free_cells(grid)
    from scipy import ndimage

    components, _ = ndimage.label(disc, structure=_CROSS)
    if not grid.contains(rc[None, :])[0] or components[rc[0], rc[1]] == 0:
        return disc
    return components == components[rc[0], rc[1]]


def visible_free_cells(
    grid: OccupancyGrid,
    depth_m: np.ndarray,
    camera: Camera,
    pose_map_camera: np.ndarray,
    *,
    max_range_m: float = 3.0,
    stride_px: int | None = None,
) -> np.ndarray:
    """HxW mask of the free cells seen by one depth image.

    Every valid depth pixel (subsampled by ``stride_px``, closer than
    ``max_range_m``) is cast as a ray from the camera to its point projected
    on the grid; the free cells along the ray up to the first non-free one are
    visible.

    Args:
        grid: occupancy grid (m, map frame).
        depth_m: HxW depth (m) along the optical axis, 0 = no reading.
        camera: intrinsics of the depth image (px).
        pose_map_camera: 4x4 camera optical frame in the map frame (m).
        max_range_m: readings beyond this are ignored (m).
        stride_px: pixel subsampling of the depth image (px); None scales it
            with the image width (:func:`ray_stride_px`).
    """
    if stride_px is None:
        stride_px = ray_stride_px(depth_m.shape[1])
    sub = np.zeros_like(depth_m, dtype=np.float64)
    sub[::stride_px, ::stride_px] = depth_m[::stride_px, ::stride_px]
    sub[(sub <= 0) | (sub > max_range_m) | ~np.isfinite(sub)] = 0.0
    pts = camera.backproject(sub).reshape(-1, 3)
    pts = pts[pts[:, 2] > 0]
    mask = np.zeros(grid.data.shape, dtype=bool)
    if pts.shape[0] == 0:
        return mask
    world = pts @ pose_map_camera[:3, :3].T + pose_map_camera[:3, 3]
    start = grid.world_to_cell(pose_map_camera[:2, 3].reshape(1, 2))[0]
    ends = np.unique(grid.world_to_cell(world[:, :2]), axis=0)
    n = int(np.abs(ends - start).max()) + 1
    t = np.linspace(0.0, 1.0, n + 1)
    ray = np.rint(start[None, None, :] + t[None, :, None] * (ends - start)[:, None, :]).astype(int)
    inside = (ray[..., 0] >= 0) & (ray[..., 0] < grid.height)
    inside &= (ray[..., 1] >= 0) & (ray[..., 1] < grid.width)
    r = np.clip(ray[..., 0], 0, grid.height - 1)
    c = np.clip(ray[..., 1], 0, grid.width - 1)
    free = free_cells(grid)[r, c] & inside
    blocked = np.cumsum(~free, axis=1) > 0
    seen = free & ~blocked
    mask[r[seen], c[seen]] = True
    return mask


__all__ = [
    "FREE_THRESHOLD",
    "RAY_COLUMNS",
    "RegionBuilder",
    "border_candidates",
    "cell_centroids",
    "footprint_cells",
    "free_cells",
    "free_space_candidates",
    "join_borders",
    "ray_stride_px",
    "regions_at",
    "relabel",
    "visible_free_cells",
]
