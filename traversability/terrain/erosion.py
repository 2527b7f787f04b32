"""Eroded relief: fractal noise shaped by hydraulic erosion (droplets) and thermal erosion
(talus), as terrain tools (World Machine, Gaea, Houdini's heightfield erode) do: valleys
carved where water gathers, sediment laid in the hollows, scree slopes at the angle of repose.

Hydraulic erosion is droplet-based (Beyer 2015, "Implementation of a method for hydraulic
erosion"; Lague's well-known version), its droplets run in numpy batches: every droplet of a
batch takes its step at once (bilinear height and gradient, a bincount to erode and deposit), and
the batches run one after the other so that later ones follow the channels the earlier ones cut.
Chosen over a grid scheme (virtual pipes, stream power) because it needs no time step or
stability condition, its few parameters are the ones terrain tools expose, and vectorised over
droplets it makes a 500 x 500 px map in about a second; droplets of one batch that meet in a
cell in the same step may take a little more than its height difference, which the thermal pass
smooths. Thermal erosion is vectorised over the grid: every cell at once sheds part of its
height above the talus slope to its lower neighbours, conserving material exactly.

Thermal erosion works in metres (the talus is a true angle); the droplets work on heights in
units of the relief's height (0 to about 1), the regime Beyer's parameters are tuned for, so
that a taller relief is carved in the same shapes.
"""

from __future__ import annotations

import numpy as np

from .noise import fractal

# the 8 neighbours (row, column offsets) of a cell and their distances in pixels
NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def _shifted(n: int, d: int) -> tuple[slice, slice]:
    """(source, destination) slices of an axis of ``n`` cells for a move of ``d`` cells."""
    return slice(max(-d, 0), n - max(d, 0)), slice(max(d, 0), n - max(-d, 0))


def thermal_erosion(heights, resolution: float, talus: float, iterations: int = 50, rate: float = 0.5) -> np.ndarray:
    """``heights`` (metres) after ``iterations`` passes of thermal erosion: where a cell stands
    above a neighbour by more than the ``talus`` angle (radians) allows, ``rate`` of half its
    largest excess slides to its lower neighbours, shared by their excess. Material is conserved
    (nothing leaves the map); slopes steeper than the talus relax towards it."""
    h = np.array(heights, dtype=np.float32)
    rows, cols = h.shape
    limits = [np.float32(np.tan(talus) * np.hypot(dr, dc) * resolution) for dr, dc in NEIGHBOURS]
    for _ in range(iterations):
        padded = np.pad(h, 1, constant_values=np.inf)  # no neighbour past the edge
        excess = [
            np.maximum(h - padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols] - limit, 0)
            for (dr, dc), limit in zip(NEIGHBOURS, limits)
        ]
        total = sum(excess)
        if not total.any():
            break
        out = np.float32(rate * 0.5) * np.maximum.reduce(excess)
        ratio = np.divide(out, total, out=np.zeros_like(out), where=total > 0)
        h -= out
        for (dr, dc), part in zip(NEIGHBOURS, excess):
            (rs, rd), (cs, cd) = _shifted(rows, dr), _shifted(cols, dc)
            h[rd, cd] += part[rs, cs] * ratio[rs, cs]
    return h


def hydraulic_erosion(
    heights,
    scale: float,
    seed: int,
    droplets: int,
    erosion: float = 0.3,
    deposition: float = 0.3,
    capacity: float = 4.0,
    inertia: float = 0.05,
    evaporation: float = 0.02,
    gravity: float = 4.0,
    min_slope: float = 0.01,
    lifetime: int = 30,
    batch: int = 4096,
) -> np.ndarray:
    """``heights`` (metres) after ``droplets`` water droplets ran down them, each from a random
    point for at most ``lifetime`` steps of one pixel: a droplet picks up sediment up to its
    capacity (``capacity`` x downhill drop x speed x water) at rate ``erosion``, lays its excess
    at rate ``deposition`` (and fills the pits it runs into), turns with ``inertia``, speeds up
    downhill with ``gravity`` and loses ``evaporation`` of its water per step; a droplet that leaves
    the map takes its sediment along, one that evaporates lays it where it stops. It erodes and
    lays on the four pixels around it (bilinear weights). The parameters are Beyer's (2015), for
    heights in units of ``scale`` metres (the relief's height: heights of about 0 to 1)."""
    rows, cols = heights.shape
    h = (np.asarray(heights, dtype=np.float64) / scale).ravel()
    rng = np.random.default_rng(seed)

    def bilinear(x, y):
        ix, iy = np.minimum(x.astype(np.int64), cols - 2), np.minimum(y.astype(np.int64), rows - 2)
        fx, fy = x - ix, y - iy
        i00 = iy * cols + ix
        corners = np.stack([i00, i00 + 1, i00 + cols, i00 + cols + 1])
        weights = np.stack([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy])
        return corners, weights, h[corners], fx, fy

    for start in range(0, int(droplets), batch):
        n = min(batch, int(droplets) - start)
        x, y = rng.uniform(0, cols - 1, n), rng.uniform(0, rows - 1, n)
        dx, dy = np.zeros(n), np.zeros(n)
        speed, water, sediment = np.ones(n), np.ones(n), np.zeros(n)
        alive = np.ones(n, dtype=bool)
        for _ in range(lifetime):
            corners, weights, (h00, h10, h01, h11), fx, fy = bilinear(x, y)
            here = weights[0] * h00 + weights[1] * h10 + weights[2] * h01 + weights[3] * h11
            gx = (h10 - h00) * (1 - fy) + (h11 - h01) * fy
            gy = (h01 - h00) * (1 - fx) + (h11 - h10) * fx
            dx, dy = dx * inertia - gx * (1 - inertia), dy * inertia - gy * (1 - inertia)
            length = np.hypot(dx, dy)
            still = length < 1e-12  # on a flat: a random direction
            turn = rng.uniform(0, 2 * np.pi, n)
            dx = np.where(still, np.cos(turn), dx / np.maximum(length, 1e-12))
            dy = np.where(still, np.sin(turn), dy / np.maximum(length, 1e-12))
            nx, ny = x + dx, y + dy
            alive &= (nx >= 0) & (nx < cols - 1) & (ny >= 0) & (ny < rows - 1)
            if not alive.any():
                break
            nx, ny = np.where(alive, nx, x), np.where(alive, ny, y)
            _, next_weights, next_heights, _, _ = bilinear(nx, ny)
            climb = (next_weights * next_heights).sum(axis=0) - here  # > 0 uphill
            carry = np.maximum(-climb, min_slope) * speed * water * capacity
            uphill, loaded = climb > 0, sediment > carry
            deposit = np.where(
                uphill, np.minimum(climb, sediment), np.where(loaded, (sediment - carry) * deposition, 0)
            )
            take = np.where(uphill | loaded, 0.0, np.minimum((carry - sediment) * erosion, -climb))
            change = np.where(alive, deposit - take, 0.0)
            sediment = sediment - change
            np.add.at(h, corners.ravel(), (weights * change).ravel())
            speed = np.sqrt(np.maximum(speed**2 - climb * gravity, 0.0))
            water = water * (1 - evaporation)
            x, y = nx, ny
        # the droplets that evaporated in the map lay what they carry where they stopped
        corners, weights, _, _, _ = bilinear(x, y)
        np.add.at(h, corners.ravel(), (weights * np.where(alive, sediment, 0.0)).ravel())
    return (h.reshape(rows, cols) * scale).astype(np.float32)


def eroded(
    shape,
    resolution,
    seed,
    height,
    feature_size=4.0,
    octaves=6,
    persistence=0.5,
    rain=0.25,
    erosion=0.3,
    talus=0.6,
    thermal_iterations=30,
):
    """Eroded hills: fractal noise of ``octaves`` octaves (the largest ``feature_size`` metres,
    each next one half as big and ``persistence`` as high) spanning ``height`` metres, carved by
    ``rain`` droplets per pixel of hydraulic erosion (pick-up rate ``erosion``) and relaxed by
    ``thermal_iterations`` passes of thermal erosion to the ``talus`` angle (radians; scree rests
    at about 0.6). The lowest point is at 0; erosion lowers the peaks, so the span is at most
    ``height``."""
    heights = fractal(shape, resolution, feature_size, seed, octaves, persistence) * height
    droplets = int(round(rain * shape[0] * shape[1]))
    heights = hydraulic_erosion(heights, height, seed + 1, droplets, erosion=erosion)
    heights = thermal_erosion(heights, resolution, talus, thermal_iterations)
    return (heights - heights.min()).astype(np.float32)


# The landscape evolution of :func:`drainage` runs in the regime of fastscapelib's own mountain
# example (cells of MODEL_CELL metres, uplift UPLIFT m/yr, steps of STEP years; its erosion
# coefficient and exponents by default), whose drainage networks are well tested, and the
# result is then scaled to the map: the shapes depend on the grid and the parameters, not on
# the units.
MODEL_CELL = 333.0  # m
UPLIFT = 1e-3  # m / yr
STEP = 2e4  # yr
# the model's grid is this much wider than the map, the map its centre: the map's own edges are
# not the base level every valley drains to
MODEL_MARGIN = 0.25


def landscape_evolution(
    cells: int, seed: int, steps: int = 50, erodibility: float = 2e-4, area_exp: float = 0.4, diffusion: float = 0.1
) -> np.ndarray:
    """(cells, cells) elevations of a landscape grown by block uplift against river incision
    and hillslope diffusion, dh/dt = U - K A^m S + D lap(h) (the stream-power law; Braun &
    Willett 2013's implicit scheme, with depressions routed through by a minimum spanning
    tree), from a surface of uniform noise, the grid's edges fixed at base level, ``steps``
    steps: fastscapelib's solvers, the library landscape modellers use (a flow router,
    depression resolution and implicit eroders that no hand-written numpy matches in speed or
    care)."""
    import fastscapelib as fs

    length = cells * MODEL_CELL
    grid = fs.RasterGrid.from_length([cells, cells], [length, length], fs.NodeStatus.FIXED_VALUE)
    flow = fs.FlowGraph(grid, [fs.SingleFlowRouter(), fs.MSTSinkResolver()])
    rivers = fs.SPLEroder(flow, k_coef=erodibility, area_exp=area_exp, slope_exp=1, tolerance=1e-5)
    hillslopes = fs.DiffusionADIEroder(grid, diffusion)
    elevation = np.random.default_rng(seed).uniform(0.0, 1.0, grid.shape)
    uplift = np.full_like(elevation, UPLIFT)
    uplift[[0, -1], :] = uplift[:, [0, -1]] = 0.0
    area = np.empty_like(elevation)
    for _ in range(steps):
        raised = elevation + STEP * uplift
        flow.update_routes(raised)
        flow.accumulate(area, 1.0)
        incised = raised - rivers.erode(raised, area, STEP)
        elevation = incised - hillslopes.erode(incised, STEP)
    return elevation


def drainage(shape, resolution, seed, height, cell=0.07, steps=50, area_exp=0.4, diffusion=0.1):
    """Hills cut by a branching network of valleys, as rivers and creeks carve real relief (a
    DEM's ridges and gullies, which droplets on noise do not make): :func:`landscape_evolution`
    on a grid of ``cell``-metre cells (a valley is a few cells wide: the real DEM test map's
    10 m cells shrunk to 6.7 cm), ``steps`` steps, the stream-power ``area_exp`` and the
    hillslope ``diffusion`` (more: rounder ridges), its centre resampled to the map (bicubic,
    as a DEM is) and spanning ``height`` metres, the lowest point at 0."""
    from .files import resample

    rows, cols = shape
    side = max(rows, cols) * resolution
    inner = max(8, int(round(side / cell)))
    outer = inner + 2 * int(round(MODEL_MARGIN * inner))
    elevation = landscape_evolution(outer, seed, steps, area_exp=area_exp, diffusion=diffusion)
    first = (outer - inner) // 2
    centre = elevation[first : first + inner, first : first + inner].astype(np.float32)
    heights = resample(centre, (max(rows, cols),) * 2)[:rows, :cols]
    heights -= heights.min()
    span = float(heights.max())
    return (heights / span * height if span > 0 else heights).astype(np.float32)
