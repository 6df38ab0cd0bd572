"""``oval pack``: dense periodic sample assemblies, made by oval itself.

The recipe is the one the manual gives for its sample assemblies (§12, §14,
§15 B): a sparse "gas" of particles with a smooth spread of sizes, in a
square (cubic) periodic cell, is compressed isotropically with friction
turned off until it is dense, carries a small isotropic stress and is in
near-equilibrium (chi1 small). The sizes are scaled so that the mass-median
diameter D50 is 1.00 (§12, with the shape plugin's exact areas/volumes and
mean radii). Every stage is an oval :class:`~oval_core.run.Run` of a
:class:`~oval_core.scene.Scene` built here; the next stage starts from
``run.current_assembly()``. Velocities and the contact history are lost
between stages, so every stage begins with a relaxation.

Stages (:func:`pack`):

1. sizes (mean radii, §12: (height + width)/4 for ovals and ellipses),
   aspect ratios and orientations drawn with the seed; D50 scaled to 1.00;
2. random sequential addition, largest first, of the particles' *bounding*
   circles (spheres) in the periodic cell, minimum image: nothing overlaps;
   bounding solids fraction 0.5 (2D) / 0.3 (3D);
3. deformation-controlled isotropic compression (icontr 000000, algori = 1,
   the manual's advice for a gas, §14.2 — a gas carries no stress to hold,
   §14.8): fast to a solids fraction well below jamming, then slowly in
   chunks, each followed by a relaxation, until the relaxed assembly carries
   a stress (optionally agitated with ``rmsvel``, §14.3);
4. for a stress target (``target_overlap``, the default, or
   ``target_pressure``): frictionless, over-compression to 4–5 times the
   target overlap and decompression to the target, under deformation
   control; then the isotropic stress held by the servo (icontr 110000 /
   111000, algori = 1, then algori = 2 for the final equilibration, §14.2)
   until chi1 is small; for a ``target_void_ratio``: compression of the
   cell to exactly that void ratio, then relaxation at fixed volume until
   chi1 is small. The knobs that differ between round and elongated
   particles are in :data:`RECIPES`; ``fix_rotation`` sets krotat = 1
   (§8.2.4) in every segment;
5. the attributes of the manual's Table 5, measured by a fresh run of the
   D-file as written (see :func:`measure`).

oval's stress targets are relative: a segment's target starts at the stress
when the segment begins and ``defrat`` is a stress *rate*. So each axis is
ramped from its own stress to the isotropic goal (one rate per axis) and
then held (defrat 0); the goal is re-set whenever the held stress has
drifted by more than 1 %.

Only numpy and click are imported with this module; the numba kernels come
in when a pack starts.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import click
import numpy as np

from oval_core.api import (
    KSHAPE_PLUGINS,
    Assembly,
    InputError,
    OvalError,
    PluginError,
    RunParameters,
    Scene,
    Segment,
    SimulationError,
    user_errors,
)

__all__ = [
    "pack",
    "series",
    "measure",
    "write_pack",
    "parse_size_dist",
    "parse_aspect",
    "parse_dim_ratio",
    "SizeDistribution",
    "AspectDistribution",
    "pack_command",
]

#: solids fraction of the bounding circles (spheres) in the gas
GAS_FRACTION = {2: 0.50, 3: 0.30}
#: solids fraction the fast compression stops at, well below jamming (frictional
#: assemblies jam looser)
FAST_FRACTION = {2: 0.78, 3: 0.58}
FAST_FRACTION_FRICTIONAL = {2: 0.72, 3: 0.52}
#: the densest void ratio a frictionless isotropic compaction can be asked for
MIN_VOID_RATIO = {2: 0.10, 3: 0.35}
#: a void-ratio target: the largest friction the compaction starts from
#: (when --friction is not given), and how close to the target it must end
VOID_RATIO_FRICTION = 0.5
VOID_RATIO_TOL = 0.003
#: the void ratio a compaction to mean overlap / D50 = 3e-4 ends at, against
#: the friction it was made with, for pack's default sizes (and aspect
#: ratios): from frictionless jamming (friction 0) to random loose packing
#: at the friction; measured on 400 particles, seed 7 (docs/pack.md). A
#: void-ratio target outside this range, widened by VOID_RATIO_MARGIN for
#: the scatter between assemblies, is refused before anything is compacted.
VOID_RATIO_RANGE = {
    "circle": ((0.0, 0.1828), (0.3, 0.2407), (0.5, 0.2680)),
    "oval": ((0.0, 0.1261), (0.3, 0.2284), (0.5, 0.2461)),
    "ellipse": ((0.0, 0.1280), (0.3, 0.2232), (0.5, 0.2580)),
    "sphere": ((0.0, 0.5362), (0.3, 0.6879), (0.5, 0.7629)),
}
VOID_RATIO_MARGIN = 0.01
#: the default target: mean overlap / D50 (oval's shipped circles)
DEFAULT_TARGET_OVERLAP = 3.0e-4
#: the largest targets accepted (kn = 1): beyond them the overlaps exceed ~1 % of D50
MAX_TARGET_OVERLAP = 1.0e-2
MAX_TARGET_PRESSURE = 1.0e-2
#: over-compression (stage 4) is needed only just above jamming, where a
#: frictionless assembly creeps; a larger target overlap is reached directly
OVERCOMPRESS_BELOW = 1.0e-3
#: the aspect ratios (long/short axis, uniform) of OVAL's oval samples
DEFAULT_ASPECT = "uniform:1.05,1.40"
DEFAULT_BETA = 45.0
DEFAULT_CHI1_TOL = 1.0e-3


@dataclass(frozen=True)
class Recipe:
    """The knobs of the stages near jamming that differ between particle families.

    ``damping``: body damping (pcrit(1), pcrit(2), pcrit(3), fractions of
    critical). ``approach_tol``: the relative miss of the target that the
    deformation-controlled approach (stage 4 (d)) accepts before the stress
    servo takes over. ``quiet``: the constant-stress hold ends when chi1 <
    ``quiet``·tol twice in a row (or < 0.1·tol once). ``final_must_improve``:
    the final algori = 2 equilibration is kept only where it is quieter than
    the hold before it.
    """

    damping: tuple[float, float, float]
    approach_tol: float
    quiet: float
    final_must_improve: bool = False


#: Round particles (and frictional packs) keep what the shipped circles and
#: spheres were made with. Frictionless elongated ones (orientation columns
#: in the D-file) settle several times faster with less damping: their
#: packings have soft rotational modes, which heavy damping slows down (300
#: ovals held at constant stress: chi1 1.5e-4 after 80 000 time units with
#: 0.05, 6e-6 with 0.01); at fixed volume they creep (the stress wanders by
#: 10-20 %), so the approach hands over to the servo sooner, and their holds
#: see creep events now and then, so twice below half the tolerance is
#: enough; algori = 2 does not quieten them further.
#: With friction the lighter damping let ovals ring into deep overlaps.
RECIPES = {
    "round": Recipe(damping=(0.05, 0.05, 0.0), approach_tol=0.02, quiet=0.3),
    "elongated": Recipe(
        damping=(0.01, 0.01, 0.0), approach_tol=0.10, quiet=0.5, final_must_improve=True
    ),
}

Progress = Callable[[str], None]


# ------------------------------------------------------------------ parsing
def _numbers(text: str, option: str, form: str) -> list[float]:
    try:
        return [float(t) for t in text.replace(":", ",").split(",") if t.strip()]
    except ValueError:
        raise InputError(f"expected {form}, got {text!r}", field=option) from None


@dataclass(frozen=True)
class SizeDistribution:
    """Particle sizes (mean radii, manual §12) before they are scaled to D50.

    ``kind`` is ``default``, ``mono``, ``uniform``, ``loguniform``,
    ``lognormal`` or ``file``; ``values`` its numbers (bounds, sigma and
    truncation in units of sigma, or the radii of a file).
    """

    kind: str
    values: tuple[float, ...] = ()
    text: str = "default"

    def draw(self, rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
        kind, v = self.kind, self.values
        if kind == "default":
            if dim == 2:
                # log-uniform over a ratio 3.11 (the spread of OVAL's Dcircls_1002_2)
                u = rng.random(n)
                return 3.11**u
            # log-normal, sigma 0.25 in ln r, truncated at -1.82 and +2.42 sigma
            # (the quartiles and the extremes of OVAL's Dsphere_1800)
            return _truncated_lognormal(rng, n, 0.25, -1.82, 2.42)
        if kind == "mono":
            return np.ones(n)
        if kind == "uniform":
            return v[0] + (v[1] - v[0]) * rng.random(n)
        if kind == "loguniform":
            return v[0] * (v[1] / v[0]) ** rng.random(n)
        if kind == "lognormal":
            return _truncated_lognormal(rng, n, v[0], v[1], v[2])
        if kind == "file":
            if len(v) != n:
                raise InputError(
                    f"the file {self.text} holds {len(v)} radii, but -n asks for {n} particles",
                    field="--size-dist",
                )
            return np.array(v, dtype=float)
        raise AssertionError(kind)  # pragma: no cover


def _truncated_lognormal(rng, n, sigma, lo, hi) -> np.ndarray:
    radius = np.empty(0)
    while radius.size < n:
        z = rng.standard_normal(2 * n)
        z = z[(z > lo) & (z < hi)]
        radius = np.concatenate([radius, np.exp(sigma * z)])
    return radius[:n]


SIZE_FORMS = (
    "'default', 'mono', 'uniform:MIN,MAX', 'loguniform:MIN,MAX', "
    "'lognormal:SIGMA[,ZMIN,ZMAX]' or the name of a file of radii"
)


def parse_size_dist(text: str | None) -> SizeDistribution:
    """``--size-dist`` text → :class:`SizeDistribution` (see :data:`SIZE_FORMS`).

    The numbers give the distribution's shape only: the sizes are scaled
    afterwards so that D50 is the one asked for (1.00 by default).
    """
    if text is None or text.strip() in ("", "default"):
        return SizeDistribution("default")
    text = text.strip()
    head, sep, tail = text.partition(":")
    head = head.strip().lower()
    if head == "mono" and not tail.strip():
        return SizeDistribution("mono", (), text)
    if sep and head in ("uniform", "loguniform"):
        v = _numbers(tail, "--size-dist", f"{head}:MIN,MAX")
        if len(v) != 2 or not 0 < v[0] <= v[1] or not all(map(math.isfinite, v)):
            raise InputError(
                f"expected {head}:MIN,MAX with 0 < MIN <= MAX, got {text!r}", field="--size-dist"
            )
        return SizeDistribution(head, tuple(v), text)
    if sep and head == "lognormal":
        v = _numbers(tail, "--size-dist", "lognormal:SIGMA[,ZMIN,ZMAX]")
        if len(v) == 1:
            v = [v[0], -2.5, 2.5]
        if len(v) != 3 or not (v[0] > 0 and v[1] < 0 < v[2]) or not all(map(math.isfinite, v)):
            raise InputError(
                "expected lognormal:SIGMA or lognormal:SIGMA,ZMIN,ZMAX with SIGMA > 0 "
                f"(in ln r) and ZMIN < 0 < ZMAX (in units of SIGMA), got {text!r}",
                field="--size-dist",
            )
        return SizeDistribution("lognormal", tuple(v), text)
    path = Path(text[5:] if text.startswith("file:") else text)
    if path.is_file():
        values = []
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for token in line.partition("#")[0].split():
                try:
                    value = float(token.replace("D", "E").replace("d", "e"))
                except ValueError:
                    raise InputError(
                        f"expected a radius, got {token!r}",
                        file=str(path),
                        line=number,
                        field="--size-dist",
                    ) from None
                if not (value > 0 and math.isfinite(value)):
                    raise InputError(
                        f"expected a radius > 0, got {token!r}",
                        file=str(path),
                        line=number,
                        field="--size-dist",
                    )
                values.append(value)
        if not values:
            raise InputError("the file holds no radii", file=str(path), field="--size-dist")
        return SizeDistribution("file", tuple(values), str(path))
    raise InputError(f"expected {SIZE_FORMS}, got {text!r}", field="--size-dist")


@dataclass(frozen=True)
class AspectDistribution:
    """Aspect ratios, uniform between ``low`` and ``high`` (manual Table 5's footnotes)."""

    low: float
    high: float
    text: str = ""

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.low == self.high:
            return np.full(n, self.low)
        return self.low + (self.high - self.low) * rng.random(n)


def parse_aspect(text: str | None) -> AspectDistribution | None:
    """``--aspect`` text: ``uniform:MIN,MAX`` or one number; None when not given."""
    if text is None:
        return None
    text = text.strip()
    head, sep, tail = text.partition(":")
    form = "'uniform:MIN,MAX' or a single ratio, e.g. 'uniform:1.05,1.40'"
    if sep and head.strip().lower() == "uniform":
        v = _numbers(tail, "--aspect", form)
    elif not sep:
        v = _numbers(text, "--aspect", form)
        v = v * 2 if len(v) == 1 else []
    else:
        v = []
    if len(v) != 2 or not (0 < v[0] <= v[1] < math.inf):
        raise InputError(f"expected {form} with 0 < MIN <= MAX, got {text!r}", field="--aspect")
    return AspectDistribution(v[0], v[1], text)


def parse_dim_ratio(text: str | None, dim: int) -> tuple[float, ...]:
    """``--dim-ratio``: the proportions of the cell's sides, e.g. ``1,1`` or ``2:1:1``."""
    if text is None or not text.strip():
        return (1.0,) * dim
    v = _numbers(text.replace("x", ","), "--dim-ratio", f"{dim} positive numbers, e.g. 1,1")
    if len(v) != dim or not all(x > 0 and math.isfinite(x) for x in v):
        raise InputError(
            f"expected {dim} positive numbers (the cell's side proportions, "
            f"x1,x2{',x3' if dim == 3 else ''}), got {text!r}",
            field="--dim-ratio",
        )
    return tuple(v)


# ------------------------------------------------------------------ shapes
@dataclass
class _Shape:
    """A shape plugin and how pack makes its particle columns.

    What the columns are is the plugin's: ``pack_columns(rng, mean_radius,
    aspect) -> (shape_params, orientations)``, and the optional
    ``elongated`` (pack draws aspect ratios), ``has_splice_angle`` (the
    D-file has β), ``check_pack_aspect(low, high, beta)`` and
    ``orientation_period`` (θ is kept in [0, period))."""

    plugin: object
    name: str
    kshape: int
    dim: int
    beta: float | None
    aspect: AspectDistribution | None

    def columns(self, rng, mean_radius: np.ndarray, aspect: np.ndarray | None):
        """(shape_params, orientations) of the D-file columns (§9.2) for the mean radii."""
        n = mean_radius.size
        params, orient = self.plugin.pack_columns(rng, mean_radius, aspect)
        params = np.asarray(params, dtype=float).reshape(n, -1)
        orient = np.asarray(orient, dtype=float).reshape(n, -1)
        return params, orient


def _load_shape(name: str, aspect: AspectDistribution | None, beta: float | None) -> _Shape:
    from oval_core.api import Registry, check_dfile_shape

    plugin = Registry().load("shape", name)
    kshape = int(getattr(plugin, "kshape", 0) or 0)
    dim = int(getattr(plugin, "dim", 0))
    if dim not in (2, 3) or not callable(getattr(plugin, "build", None)):
        raise PluginError(f"shape plugin '{name}' does not declare dim 2 or 3 and build()")
    if not callable(getattr(plugin, "pack_columns", None)):
        raise PluginError(
            f"oval pack cannot make particles of shape '{name}' (kshape {kshape}): its plugin "
            "has no pack_columns(rng, mean_radius, aspect) -> (shape_params, orientations)"
        )
    # the D-file must be writable before anything is compacted
    check_dfile_shape(plugin)
    # None: the plugin does not say, and takes the aspect ratios as given
    elongated = getattr(plugin, "elongated", None)
    if aspect is not None and elongated is False:
        raise InputError(
            f"aspect ratios apply to elongated particles; {name} particles have none",
            field="--aspect",
        )
    if elongated and aspect is None:
        aspect = parse_aspect(DEFAULT_ASPECT)
    if getattr(plugin, "has_splice_angle", False):
        beta = DEFAULT_BETA if beta is None else float(beta)
        if not 0.0 < beta <= 90.0:
            raise InputError(
                f"expected the splice angle in degrees, 0 < beta <= 90, got {beta}", field="--beta"
            )
    else:
        beta = None
    check = getattr(plugin, "check_pack_aspect", None)
    if check is not None and aspect is not None:
        check(aspect.low, aspect.high, beta)
    return _Shape(plugin, name, kshape, dim, beta, aspect)


def mass_median_diameter(mean_radius: np.ndarray, volume: np.ndarray) -> float:
    """D50 (manual §12): the diameter 2·(mean radius) of the particle at which the
    cumulative mass (area in 2D), smallest first, reaches one half; as
    :meth:`oval_core.run.Run.d50` computes it."""
    order = np.argsort(mean_radius)
    cumulative = np.cumsum(volume[order])
    k = int(np.searchsorted(cumulative, 0.5 * cumulative[-1]))
    return 2.0 * float(mean_radius[order][min(k, mean_radius.size - 1)])


def _particles(shape: _Shape, rng, mean_radius, aspect, d50: float | None):
    """Shape columns scaled so that D50 = ``d50`` (None: as drawn), and their ShapeData."""
    n = mean_radius.size
    empty = Assembly(
        kshape=shape.kshape,
        shape=shape.plugin.name,
        dim=shape.dim,
        xcell=np.eye(3),
        shape_params=np.zeros((n, 1)),
        positions=np.zeros((n, 3)),
        orientations=np.zeros((n, 0)),
        beta=shape.beta,
        source="oval pack",
    )
    state = rng.bit_generator.state

    def build(radius):
        params, orient = shape.columns(rng, radius, aspect)
        assembly = replace(empty, shape_params=params, orientations=orient)
        try:
            return assembly, shape.plugin.build(assembly)
        except InputError as exc:
            raise InputError(
                f"shape '{shape.name}' refuses the particles pack made: {exc.detail}",
                field=exc.field,
            ) from None

    assembly, data = build(mean_radius)
    if d50 is None:
        return assembly, data
    # the mean radius is proportional to the size, so one rescaling gives D50
    # exactly; the same random orientations are drawn again
    scale = mass_median_diameter(np.asarray(data.mean_radius), np.asarray(data.volume)) / d50
    rng.bit_generator.state = state
    assembly, data = build(mean_radius / scale)
    got = mass_median_diameter(np.asarray(data.mean_radius), np.asarray(data.volume))
    if abs(got / d50 - 1.0) > 1e-9:
        raise PluginError(
            f"shape '{shape.name}': scaling the sizes did not scale the mean radii "
            f"(D50 {got:.6g}, wanted {d50:g})"
        )
    return assembly, data


# ------------------------------------------------------------------ the gas
def random_sequential_addition(bound_radius, dim, phi, dim_ratio, rng):
    """Place bounding circles (spheres), largest first, at random non-overlapping
    places (periodic minimum image) in a box of the given side proportions
    and bounding solids fraction ``phi``. Returns (sides (dim,), positions (n, 3))."""
    from oval_core.api import first_free

    radius = np.asarray(bound_radius, dtype=float)
    n = radius.size
    if dim == 2:
        solid = float(np.sum(np.pi * radius**2))
    else:
        solid = float(np.sum(4.0 / 3.0 * np.pi * radius**3))
    ratio = np.asarray(dim_ratio, dtype=float)
    scale = (solid / phi) ** (1.0 / dim)
    sides = scale * ratio / float(np.prod(ratio)) ** (1.0 / dim)
    # a particle must not reach two images of another: sides > 4 bounding radii
    if sides.min() <= 4.0 * radius.max():
        raise InputError(
            f"{n} particles are too few for a periodic cell: its narrowest side "
            f"({sides.min():.4g}) must exceed twice the largest particle ({4 * radius.max():.4g}); "
            "ask for more particles (-n) or a squarer --dim-ratio",
            field="-n",
        )
    nbin = np.ones(3, dtype=np.int64)
    nbin[:dim] = np.maximum(1, (sides / (2.0 * radius.max())).astype(np.int64))
    side3 = np.ones(3)
    side3[:dim] = sides
    width = side3 / nbin
    head = -np.ones(int(np.prod(nbin)), dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    placed = np.zeros((n, dim))
    placed_radius = np.zeros(n)
    order = np.argsort(-radius, kind="stable")
    for count, index in enumerate(order):
        r = radius[index]
        for _attempt in range(100000):
            trial = rng.random((64, dim)) * sides
            t = first_free(trial, r, placed, placed_radius, head, nxt, nbin, side3, width)
            if t >= 0:
                break
        else:  # pragma: no cover - phi is far below the RSA limit
            raise OvalError(f"random sequential addition failed after {count} particles")
        placed[count] = trial[t]
        placed_radius[count] = r
        c = [min(int(trial[t, d] / width[d]), nbin[d] - 1) for d in range(dim)] + [0] * (3 - dim)
        flat = (c[0] * nbin[1] + c[1]) * nbin[2] + c[2]
        nxt[count] = head[flat]
        head[flat] = count
    positions = np.zeros((n, 3))
    positions[order, :dim] = placed
    return sides, positions


# ------------------------------------------------------------------ stages
class _Stager:
    """Runs successive oval scenes on one assembly, keeping the totals and a log."""

    def __init__(
        self,
        assembly,
        shape_name,
        out_dir,
        d50,
        friction=0.0,
        rmsvel=0.0,
        seed=0,
        progress: Progress | None = None,
        recipe: Recipe = RECIPES["round"],
        fix_rotation: bool = False,
    ):
        self.assembly = assembly
        self.dim = assembly.dim
        self.shape_name = shape_name
        self.out_dir = out_dir
        self.d50 = d50
        self.friction = friction
        self.rmsvel = rmsvel
        self.seed = seed
        self.progress = progress
        self.recipe = recipe
        self.krotat = 1 if fix_rotation else 0
        self.light = recipe.damping
        self.time = 0.0  # total simulated time
        self.cycles = 0
        self.run = None
        self.stage_no = 0
        self.started = time.perf_counter()

    def stage(
        self,
        segments,
        *,
        algori=1,
        pcrit=(0.2, 0.2, 0.0),
        nloop1=3,
        servo=None,
        label="",
        agitate=False,
    ) -> dict:
        from oval_core.api import Run

        if self.krotat:
            # rotations prevented (krotat = 1, §8.2.4) in every segment; the
            # manual advises against algori = 2 then, so the hold's algori = 1
            segments = [replace(segment, krotat=self.krotat) for segment in segments]
            if algori == 2:
                algori, servo = 1, {"gain": 0.02, "max_rate": 2e-5}
        params = RunParameters(
            title=f"oval pack: {label}",
            algori=algori,
            nloop1=nloop1,
            iupdtm=200,
            kn=1.0,
            kratio=1.0,
            frict=self.friction,
            frictw=self.friction,
            rho=0.0,
            sep=0.4,
            pcrit=tuple(pcrit),
            dt=0.0,
        )
        if agitate and self.rmsvel > 0.0:
            # random velocities (§8.1.23–24, §14.3), a different draw each stage
            params.rmsvel = self.rmsvel
            params.xseed = float(self.seed) + 0.001 * (self.stage_no + 1) + 0.5
        scene = Scene(
            name="pack",
            params=params,
            segments=list(segments),
            assembly=self.assembly,
            plugins={
                "shape": self.shape_name,
                "contact": "linear",
                "boundary": "periodic",
                "control": "servo",
                "writers": [],
            },
            plugin_params={"control.servo": dict(servo)} if servo else {},
        )
        run = Run(scene, out_dir=self.out_dir)
        run.run()
        self.run = run
        self.assembly = run.current_assembly()
        self.time += float(run.time)
        self.cycles += int(run.cycles)
        self.stage_no += 1
        state = self.state()
        if self.progress is not None:
            self.progress(
                f"  [{self.stage_no:3d}] {time.perf_counter() - self.started:6.1f}s "
                f"{label:<28s} t={self.time:9.0f} "
                f"phi={state['phi']:.4f} p={state['p']:.3e} Z={state['z']:.3f} "
                f"ovl/D50={state['overlap']:.3e} chi1={state['chi1']:.2e}"
            )
        return state

    def state(self) -> dict:
        run = self.run
        record = run.macro()
        dim = self.dim
        stress = record["stress"][:dim, :dim]
        return {
            "p": -float(np.trace(stress)) / dim,
            "stress": np.diag(stress).copy(),
            "phi": run.volume_solid / run.cell_volume(),
            "z": 2.0 * run.touching_pairs() / run.n,  # neighbours, not contact points
            "contacts": record["ntacts"],
            "overlap": float(run.mean_overlap) / self.d50,
            "chi1": record["chi1"],
        }

    def settle(self, pcrit, tol, most=10) -> dict:
        """Relax at fixed volume until the mean stress stops changing (and the
        force imbalance is small)."""
        state = self.state()
        for _ in range(most):
            before = state["p"]
            state = self.stage([relax_segment(2000)], pcrit=pcrit, label="relax (fixed volume)")
            if abs(state["p"] - before) < 0.01 * state["p"] and state["chi1"] < 2.0 * tol:
                break
        return state


def strain_segment(dim: int, rate: float, duration: float, ipts: int = 1000) -> Segment:
    """Isotropic deformation control: F11 = F22 (= F33) rate ``rate``."""
    defrat = [rate if c < dim else 0.0 for c in range(3)] + [0.0, 0.0, 0.0]
    return Segment(
        icontr="000000", defrat=tuple(defrat), igoal=70, finalv=float(duration), ipts=ipts
    )


def relax_segment(duration: float, ipts: int = 1000) -> Segment:
    return Segment(icontr="000000", defrat=(0.0,) * 6, igoal=70, finalv=float(duration), ipts=ipts)


def stress_segment(dim: int, rate, duration: float, ipts: int = 1000) -> Segment:
    """Isotropic stress control (icontr 110000 / 111000): the targets of σ11,
    σ22 (, σ33) start at the stress at the segment start and move at
    ``rate`` (one number, or one per axis; compression negative)."""
    icontr = "110000" if dim == 2 else "111000"
    rates = np.broadcast_to(np.asarray(rate, dtype=float), (dim,))
    defrat = [float(rates[c]) if c < dim else 0.0 for c in range(3)] + [0.0, 0.0, 0.0]
    return Segment(icontr=icontr, defrat=tuple(defrat), igoal=70, finalv=float(duration), ipts=ipts)


class _Target:
    """A stress target: the mean overlap / D50 (``overlap``) or the mean
    stress magnitude (``pressure``). For linear contacts the stress is
    proportional to the overlaps, which turns one into the other; the last
    ratio seen stands in while the assembly carries no stress."""

    def __init__(self, kind: str, value: float) -> None:
        self.kind = kind
        self.value = value
        self.overlap_per_pressure = None

    def _ratio(self, state) -> float:
        if state["p"] > 0.0 and state["overlap"] > 0.0:
            self.overlap_per_pressure = state["overlap"] / state["p"]
        if self.overlap_per_pressure is None:
            raise SimulationError("the assembly carries no stress: it did not jam")
        return self.overlap_per_pressure

    def reached(self, state) -> bool:
        return state["overlap" if self.kind == "overlap" else "p"] > self.value

    def beyond(self, state, factor: float) -> bool:
        return state["overlap" if self.kind == "overlap" else "p"] > factor * self.value

    def error(self, state) -> float:
        """Relative miss of the target (signed)."""
        if self.kind == "overlap":
            return state["overlap"] / self.value - 1.0
        return state["p"] / self.value - 1.0

    def goal_overlap(self, state) -> float:
        if self.kind == "overlap":
            return self.value
        return self._ratio(state) * self.value

    def goal_pressure(self, state) -> float:
        if self.kind == "overlap":
            if state["overlap"] > 0.0:
                self._ratio(state)
                return state["p"] * self.value / state["overlap"]
            return self.value / self._ratio(state)
        return self.value


def _through_the_gas(
    st: _Stager, phi_start: float, phi_end: float, rate: float = 2e-4, exact: bool = False
) -> dict:
    """Affine isotropic compression from solids fraction phi_start to phi_end
    (``exact``: in a whole number of time steps, so it ends on phi_end)."""
    dim = st.dim
    stretch = (phi_start / phi_end) ** (1.0 / dim)
    duration = (1.0 - stretch) / rate
    if exact:
        duration = float(max(1, math.ceil(duration)))
        rate = (1.0 - stretch) / duration
    return st.stage(
        [strain_segment(dim, -rate, duration), relax_segment(200)],
        pcrit=(0.2, 0.2, 0.0),
        label="fast compression",
        agitate=True,
    )


def _compact_to_stress(
    st: _Stager,
    target: _Target,
    phi_gas: float,
    tol: float,
    hold_chunk: float = 10000.0,
    max_hold_chunks: int = 30,
) -> dict:
    """Stages 3–4 for a stress target; the assembly is left in ``st``."""
    dim = st.dim
    damp = (0.2, 0.2, 0.0)
    # (a) through the gas quickly: affine compression well below jamming
    fast = FAST_FRACTION_FRICTIONAL if st.friction > 0.0 else FAST_FRACTION
    state = _through_the_gas(st, phi_gas, fast[dim])

    # (b) slowly, in chunks, each followed by a relaxation (defrat 0), until
    # the relaxed assembly carries a stress: it is about jammed
    rate = 2e-5
    for _ in range(200):
        state = st.stage(
            [strain_segment(dim, -rate, 500.0), relax_segment(600)],
            pcrit=damp,
            label=f"compress {rate:.0e} x 500",
            agitate=True,
        )
        # jammed: a frictionless assembly needs more than dim + 1 contacts a
        # particle, a frictional one (isostatic at dim + 1) more than dim
        if target.reached(state) and state["z"] > dim + (1.0 if st.friction == 0.0 else 0.0):
            break
    else:
        raise SimulationError("the assembly did not jam during the compaction")

    # (c) over-compress slowly, in small strain steps each followed by
    # relaxations at fixed volume (lightly damped), until the relaxed
    # assembly is well jammed: overlaps several times the target. Just above
    # jamming a frictionless assembly creeps for a long time; well above it,
    # it settles quickly. (c) and (d) are for frictionless assemblies: a
    # frictional one just jammed would be made denser by (c) (friction keeps
    # it there) and loses its contacts when relaxed at fixed volume in (d);
    # it goes straight to the stress control of (e), which cannot unjam it.
    light = st.light
    frictionless = st.friction == 0.0
    if frictionless and target.goal_overlap(state) < OVERCOMPRESS_BELOW:
        for _ in range(40):
            state = st.stage(
                [strain_segment(dim, -5e-6, 2e-3 / 5e-6), relax_segment(2000)],
                pcrit=light,
                label="over-compress 2e-3",
            )
            if target.beyond(state, 5.0):
                state = st.settle(light, tol, most=6)
                if target.beyond(state, 4.0):
                    break
        else:
            raise SimulationError("the assembly did not jam during the over-compression")

    # (d) to the target overlap under deformation control, each step
    # followed by relaxations; the overlap's response to the strain (about
    # half the affine one) is measured as it goes
    slope = 0.5  # d(mean overlap)/d(volumetric strain per axis)
    steps = max(12, int(abs(state["overlap"] - target.goal_overlap(state)) / slope / 2e-3) + 6)
    for _ in range(steps if frictionless else 0):
        if abs(target.error(state)) < st.recipe.approach_tol:
            break
        before = state["overlap"]
        strain = (state["overlap"] - target.goal_overlap(state)) / slope
        strain = max(min(strain, 2e-3), -2e-3)
        rate = 5e-7 if abs(strain) < 2e-4 else 1e-6
        state = st.stage(
            [strain_segment(dim, math.copysign(rate, strain), abs(strain) / rate)],
            pcrit=light,
            label=f"decompress {strain:+.2e}",
        )
        state = st.settle(light, tol, most=4)
        if abs(strain) > 2e-5 and state["overlap"] != before:
            slope = min(max((before - state["overlap"]) / strain, 0.1), 1.0)

    # (e) isotropic stress control (icontr 110000 / 111000) at the mean
    # stress of the target, algori = 1, in long chunks. Held at constant
    # stress, a frictionless assembly just above jamming compacts a little
    # until it finds a stable state, and then chi1 falls by orders of
    # magnitude (held at fixed volume it keeps creeping). Each axis is
    # ramped from its own stress to the isotropic goal, so the final stress
    # is isotropic.
    servo = {"gain": 0.02, "max_rate": 2e-5}
    p_goal = target.goal_pressure(state)
    quiet = 0
    best = None
    for chunk in range(max_hold_chunks):
        segments = [relax_segment(20)]
        if chunk == 0 or abs(target.error(state)) > 0.01:
            p_goal = target.goal_pressure(state)
            segments.append(stress_segment(dim, (-p_goal - state["stress"]) / 1000.0, 1000.0))
        segments.append(stress_segment(dim, 0.0, hold_chunk))
        state = st.stage(segments, pcrit=light, servo=servo, label=f"hold p={p_goal:.4e}")
        if abs(target.error(state)) < 0.01 and (best is None or state["chi1"] < best[0]):
            best = (state["chi1"], st.assembly, state)
        quiet = quiet + 1 if state["chi1"] < st.recipe.quiet * tol else 0
        if state["chi1"] < 0.1 * tol or quiet >= 2:
            break
    if best is not None:  # go on from the quietest state seen
        st.assembly, state = best[1], best[2]

    # (f) final equilibration with algori = 2 (a dense assembly, §14.2), the
    # target stress held; the quietest of a few tries is kept
    servo = {"gain": 0.5, "max_rate": 1e-5}
    start_assembly, start_state = st.assembly, state
    best = None
    if st.recipe.final_must_improve:
        best = (state["chi1"], st.assembly, state, abs(target.error(state)) < 0.015)
    quiet_already = best is not None and best[3] and best[0] < 0.2 * tol
    for _ in range(0 if quiet_already else 4):
        p_goal = target.goal_pressure(start_state)
        st.assembly = start_assembly if best is None else best[1]
        base = start_state if best is None else best[2]
        state = st.stage(
            [
                relax_segment(20),
                stress_segment(dim, (-p_goal - base["stress"]) / 200.0, 200.0),
                stress_segment(dim, 0.0, 500.0),
            ],
            algori=2,
            nloop1=3,
            pcrit=light,
            servo=servo,
            label=f"algori={1 if st.krotat else 2} hold p={p_goal:.4e}",
        )
        ok = abs(target.error(state)) < 0.015
        # a try on target beats one off it; among equals the quieter wins
        if (
            best is None
            or (ok and (not best[3] or state["chi1"] < best[0]))
            or (not ok and not best[3] and state["chi1"] < best[0])
        ):
            best = (state["chi1"], st.assembly, state, ok)
        if ok and state["chi1"] < 0.2 * tol:
            break
    st.assembly, state = best[1], best[2]
    return state


def _void_ratio(state) -> float:
    return 1.0 / state["phi"] - 1.0


def _hold_chunk(st: _Stager, target: _Target, state: dict, duration: float) -> dict:
    """One stage at the stager's friction: the isotropic stress of ``target``
    ramped from each axis's own stress (1000 time units) and held by the
    servo for ``duration``."""
    dim = st.dim
    p_goal = target.goal_pressure(state)
    segments = [
        relax_segment(20),
        stress_segment(dim, (-p_goal - state["stress"]) / 1000.0, 1000.0),
    ]
    if duration > 0.0:
        segments.append(stress_segment(dim, 0.0, duration))
    return st.stage(
        segments,
        pcrit=st.light,
        servo={"gain": 0.02, "max_rate": 2e-5},
        label=f"mu={st.friction:.4f} p={p_goal:.3e}",
    )


#: the length of one hold at a lowered friction (time units), and how many
#: a friction gets before the next is tried
FRICTION_HOLD = 10000.0
FRICTION_HOLDS = 6


def _compact_to_void_ratio(
    st: _Stager, void_ratio: float, phi_gas: float, tol: float, e_tol: float
) -> dict:
    """Stages 3–4 for a void-ratio target, the way packing tools reach a
    porosity (YADE's compaction with a friction lowered step by step):

    1. compaction to Table 5's small overlap (:data:`DEFAULT_TARGET_OVERLAP`,
       held as an isotropic stress) at the stager's starting friction, which
       jams loose;
    2. the friction halved, again and again, each held under the same stress
       in chunks of :data:`FRICTION_HOLD`: with less friction the assembly
       creeps into denser states, until the void ratio is within ``e_tol``
       of the goal (or a friction stops creeping and the next is tried);
    3. when the last chunk crept past the goal, it is run again from its
       start for a bisected time, so the creep stops at the goal;
    4. the starting friction is put back and the stress held until chi1 is
       small: the creep stops where it is (the report's ``friction`` is the
       starting one, ``friction_lowered_to`` the lowest).

    Raises SimulationError when this assembly's own range misses the goal:
    looser than it jams at the starting friction, or denser than it creeps
    to without friction."""
    target = _Target("overlap", DEFAULT_TARGET_OVERLAP)
    state = _compact_to_stress(st, target, phi_gas, tol)
    e = _void_ratio(state)
    mu_start = st.friction
    st.lowest_friction = mu_start
    if e < void_ratio - e_tol:
        raise SimulationError(
            f"void ratio {void_ratio:g} is looser than this assembly jams at friction "
            f"{mu_start:g} (e = {e:.4f} at mean overlap / D50 {state['overlap']:.2e}); "
            "ask for a smaller --target-void-ratio or a larger --friction"
        )
    if e <= void_ratio + e_tol:
        return state
    # lowered until just above the goal (the settling at the end packs a little)
    aim = void_ratio + 0.3 * e_tol
    mu, before = mu_start, (st.assembly, state)
    while e > aim:
        if mu == 0.0:
            raise SimulationError(
                f"void ratio {void_ratio:g} is denser than this assembly creeps to without "
                f"friction (e = {e:.4f} at mean overlap / D50 {state['overlap']:.2e}); ask "
                "for a larger --target-void-ratio, or for a denser pack a larger "
                "--target-overlap instead"
            )
        mu = 0.5 * mu if mu > 0.01 else 0.0
        st.friction = st.lowest_friction = mu
        for _ in range(FRICTION_HOLDS):
            before = (st.assembly, state)
            previous = e
            state = _hold_chunk(st, target, state, FRICTION_HOLD)
            e = _void_ratio(state)
            settled = state["chi1"] < st.recipe.quiet * tol and previous - e < 0.1 * e_tol
            if e <= aim or settled:
                break
    if e < void_ratio - e_tol:
        state = _stop_the_creep(st, target, before, void_ratio, e_tol)
    # the starting friction back: the creep stops, the assembly settles
    st.friction = mu_start
    for _ in range(FRICTION_HOLDS):
        state = _hold_chunk(st, target, state, FRICTION_HOLD)
        if abs(target.error(state)) < 0.02 and state["chi1"] < st.recipe.quiet * tol:
            break
    return state


def _stop_the_creep(st: _Stager, target: _Target, before, void_ratio: float, e_tol: float):
    """The last hold crept past the goal: run it again from its start, for a
    time bisected until the void ratio where it stops is just above the goal
    (the settling at the starting friction that follows packs it a little
    more)."""
    assembly, start = before
    aim = void_ratio + 0.3 * e_tol  # as _compact_to_void_ratio's
    low, high = 0.0, FRICTION_HOLD
    best = None
    for _ in range(8):
        duration = float(round(0.5 * (low + high)))
        st.assembly = assembly
        state = _hold_chunk(st, target, start, duration)
        e = _void_ratio(state)
        if best is None or abs(e - aim) < abs(_void_ratio(best[1]) - aim):
            best = (st.assembly, state)
        if abs(e - aim) <= 0.6 * e_tol:
            break
        low, high = (duration, high) if e > aim else (low, duration)
    st.assembly = best[0]
    return best[1]


def wrap(assembly: Assembly, orientation_period: float | None = None) -> Assembly:
    """Bring every centre into the (diagonal) cell, [0, L) on each axis, and a
    single orientation angle into [0, ``orientation_period``) (the shape
    plugin's: 180° for ovals and ellipses; None leaves it)."""
    side = np.diag(assembly.xcell)[: assembly.dim]
    pos = assembly.positions.copy()
    pos[:, : assembly.dim] = np.mod(pos[:, : assembly.dim], side)
    orient = assembly.orientations
    if orientation_period is not None and orient.shape[1] == 1:
        orient = np.mod(orient, float(orientation_period))
    return replace(assembly, positions=pos, orientations=orient)


# ------------------------------------------------------------------ measuring
def measure(
    assembly: Assembly,
    *,
    shape: str | None = None,
    friction: float = 0.0,
    settle: float = 0.0,
    out_dir: str | Path | None = None,
) -> dict:
    """The manual's Table 5 attributes of an assembly, as a fresh oval run of
    it sees them (at time 0: tangential forces zero, normal forces from the
    overlaps; linear contacts kn = 1, ``friction``).

    Keys: ``n``, ``void_ratio``, ``solids_fraction``, ``contacts`` (particle
    pairs in contact), ``contact_points`` (the same but for a shape with
    several contact points per pair, which counts each), ``coordination``
    (2·contacts/N), ``d50`` (mass-median, §12),
    ``overlap_d50`` (mean overlap / D50: the manual's "dimensionless
    overlap"), ``overlap_ratio`` (mean overlap / diameter of the
    mean-volume particle, what Table 5's figures for OVAL's own files
    match), ``max_overlap_d50``, ``stress`` (diagonal), ``mean_stress``
    (trace/dim, compression negative), ``chi1`` (at time 0), and with
    ``settle`` > 0 ``chi1_after`` (after that long at rest, §14.4).
    """
    from oval_core.api import Run

    dim = assembly.dim
    params = RunParameters(
        title="oval pack: measure",
        algori=2,
        nloop1=8,
        iupdtm=200,
        kn=1.0,
        kratio=1.0,
        frict=friction,
        frictw=friction,
        rho=0.0,
        sep=0.4,
        pcrit=(0.05, 0.05, 0.0),
        dt=0.0,
    )
    scene = Scene(
        name="measure",
        params=params,
        segments=[Segment(icontr="000000", igoal=70, finalv=max(settle, 1.0), ipts=2)],
        assembly=assembly,
        plugins={
            "shape": shape or KSHAPE_PLUGINS[assembly.kshape],
            "contact": "linear",
            "boundary": "periodic",
            "control": "servo",
            "writers": [],
        },
    )
    with tempfile.TemporaryDirectory(prefix="oval_pack_") as tmp:
        run = Run(scene, out_dir=out_dir or tmp)
        s = run.summary_start
        record = run.macro()
        stress = np.diag(record["stress"])[:dim]
        d50 = run.d50()
        touching = run.contacts()
        # linear contacts: fn = (kn/2)·overlap = mparams[0]·overlap (no damping at rest)
        overlaps = run.cfn[touching] / run.mparams[0]
        out = {
            "file": assembly.source,
            "shape": run.shape.name,
            "kind": getattr(run.shape, "label", run.shape.name),
            "n": run.n,
            "void_ratio": s["void_ratio"],
            "solids_fraction": s["solids_fraction"],
            "contacts": s["contact_pairs"],
            "contact_points": s["contacts"],
            "coordination": s["coordination"],
            "d50": d50,
            "overlap_d50": float(run.mean_overlap) / d50,
            "overlap_ratio": s["overlap_ratio"],
            "mean_volume_diameter": run.mean_volume_diameter(),
            "max_overlap_d50": float(overlaps.max()) / d50 if overlaps.size else 0.0,
            "stress": stress,
            "mean_stress": float(np.mean(stress)),
            "chi1": record["chi1"],
            "chi1_start": record["chi1"],
            "radius_min": float(run.radius.min()),
            "radius_max": float(run.radius.max()),
            "cell": np.diag(run.cell_matrix())[:dim].copy(),
        }
        if settle > 0.0:
            run.run()
            out["chi1_after"] = run.macro()["chi1"]
    return out


# ------------------------------------------------------------------ packing
def _check_request(
    n, dim, target_void_ratio, target_pressure, target_overlap, friction, rmsvel, chi1_tol, d50
) -> None:
    if not isinstance(n, int | np.integer) or n < 2:
        raise InputError(
            f"expected the number of particles, an integer >= 2, got {n!r}", field="-n"
        )
    given = [
        name
        for name, v in (
            ("--target-void-ratio", target_void_ratio),
            ("--target-pressure", target_pressure),
            ("--target-overlap", target_overlap),
        )
        if v is not None
    ]
    if len(given) > 1:
        raise InputError(f"give one target, not {' and '.join(given)}", field=given[1])
    if target_void_ratio is not None:
        e_min = MIN_VOID_RATIO[dim]
        if not (math.isfinite(target_void_ratio) and target_void_ratio > e_min):
            raise InputError(
                f"void ratio {target_void_ratio:g} is impossible for a frictionless isotropic "
                f"compaction in {dim}D: expected e > {e_min:g} (and below the gas's void ratio)",
                field="--target-void-ratio",
            )
    if target_pressure is not None and not 0.0 < target_pressure <= MAX_TARGET_PRESSURE:
        raise InputError(
            f"expected a mean stress magnitude 0 < p <= {MAX_TARGET_PRESSURE:g} (compressive; "
            f"kn = 1, so p = {MAX_TARGET_PRESSURE:g} gives overlaps of about 1 % of D50), "
            f"got {target_pressure:g}",
            field="--target-pressure",
        )
    if target_overlap is not None and not 0.0 < target_overlap <= MAX_TARGET_OVERLAP:
        raise InputError(
            f"expected a mean overlap / D50 in 0 < x <= {MAX_TARGET_OVERLAP:g}, "
            f"got {target_overlap:g}",
            field="--target-overlap",
        )
    for option, value in (("--friction", friction), ("--rmsvel", rmsvel)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InputError(f"expected a value >= 0, got {value:g}", field=option)
    if not chi1_tol > 0.0:
        raise InputError(f"expected a tolerance > 0, got {chi1_tol:g}", field="--chi1-tol")
    if d50 is not None and not (d50 > 0.0 and math.isfinite(d50)):
        raise InputError(f"expected D50 > 0 (or none: sizes as given), got {d50:g}", field="--d50")


def _start_friction(friction: float | None, target_void_ratio: float | None) -> float:
    """The friction the compaction starts with: as given, else 0 for a stress
    target and :data:`VOID_RATIO_FRICTION` for a void-ratio target (which is
    reached by lowering it)."""
    if friction is not None:
        return friction
    return 0.0 if target_void_ratio is None else VOID_RATIO_FRICTION


def reachable_void_ratios(shape: str, friction: float) -> tuple[float, float] | None:
    """(densest, loosest) void ratio a compaction of pack's default particles
    of ``shape`` to Table 5's small overlap reaches with a friction lowered
    from ``friction`` (:data:`VOID_RATIO_RANGE`, without the margin); the
    loosest is ``inf`` beyond the frictions measured; None for a shape not
    measured."""
    table = VOID_RATIO_RANGE.get(shape)
    if table is None:
        return None
    mus = [mu for mu, _ in table]
    es = [e for _, e in table]
    loosest = float(np.interp(friction, mus, es)) if friction <= mus[-1] else math.inf
    return es[0], loosest


def _check_void_ratio_range(shape: _Shape, target_void_ratio, friction, known: bool) -> None:
    """Refuse, before anything is compacted, a void ratio the protocol cannot
    reach for the particles asked for (where their range is measured)."""
    if target_void_ratio is None or not known:
        return
    reach = reachable_void_ratios(shape.name, friction)
    if reach is None:
        return
    lo, hi = reach[0] - VOID_RATIO_MARGIN, reach[1] + VOID_RATIO_MARGIN
    if lo <= target_void_ratio <= hi:
        return
    if math.isinf(hi):
        span = f"e >= {lo:.3f} (frictionless jamming and looser)"
    else:
        span = (
            f"{lo:.3f} <= e <= {hi:.3f} (frictionless jamming to random loose packing "
            f"at friction {friction:g})"
        )
    if target_void_ratio > hi:
        hint = "a larger --friction, which jams looser"
    else:
        hint = "--target-overlap or --target-pressure for a denser pack with larger overlaps"
    raise InputError(
        f"void ratio {target_void_ratio:g} is out of reach for {shape.name} particles "
        f"compacted to mean overlap / D50 {DEFAULT_TARGET_OVERLAP:g} with a friction lowered "
        f"from {friction:g}: expected {span}; ask for a void ratio in that range or {hint}",
        field="--target-void-ratio",
    )


def _as_sizes(sizes) -> SizeDistribution:
    if isinstance(sizes, SizeDistribution):
        return sizes
    if sizes is None or isinstance(sizes, str | Path):
        return parse_size_dist(None if sizes is None else str(sizes))
    values = np.asarray(sizes, dtype=float).ravel()
    if values.size == 0 or not np.all(values > 0):
        raise InputError("expected positive radii", field="--size-dist")
    return SizeDistribution("file", tuple(values.tolist()), "<radii>")


def _as_aspect(aspect) -> AspectDistribution | None:
    if aspect is None or isinstance(aspect, AspectDistribution):
        return aspect
    if isinstance(aspect, str):
        return parse_aspect(aspect)
    low, high = (float(aspect), float(aspect)) if np.isscalar(aspect) else map(float, aspect)
    return parse_aspect(f"uniform:{low!r},{high!r}")


def _draw(shape: _Shape, n: int, sizes: SizeDistribution, rng):
    radius = sizes.draw(rng, n, shape.dim)
    aspect = shape.aspect.draw(rng, n) if shape.aspect is not None else None
    return radius, aspect


def _pack_drawn(
    shape: _Shape,
    assembly: Assembly,
    data,
    rng,
    *,
    dim_ratio,
    target_void_ratio,
    target_pressure,
    target_overlap,
    friction,
    rmsvel,
    chi1_tol,
    seed,
    progress,
    label,
    fix_rotation=False,
) -> tuple[Assembly, dict]:
    """Place, compact and measure particles whose columns are made."""
    dim = shape.dim
    started = time.perf_counter()
    bound = np.asarray(data.bound_radius, dtype=float)
    solid = float(np.sum(data.volume))
    bounding = float(np.sum(np.pi * bound**2 if dim == 2 else 4.0 / 3.0 * np.pi * bound**3))
    phi_gas = GAS_FRACTION[dim] * (solid / bounding)  # solids fraction of the gas
    e_gas = 1.0 / phi_gas - 1.0
    if target_void_ratio is not None and not target_void_ratio < e_gas:
        raise InputError(
            f"void ratio {target_void_ratio:g} is impossible: the gas that pack compacts has "
            f"e = {e_gas:.4g}; expected {MIN_VOID_RATIO[dim]:g} < e < {e_gas:.4g}",
            field="--target-void-ratio",
        )
    sides, positions = random_sequential_addition(bound, dim, GAS_FRACTION[dim], dim_ratio, rng)
    xcell = np.eye(3)
    xcell[np.arange(dim), np.arange(dim)] = sides
    gas = replace(assembly, xcell=xcell, positions=positions, source=f"gas {label}")
    d50 = mass_median_diameter(np.asarray(data.mean_radius), np.asarray(data.volume))
    if progress is not None:
        progress(
            f"{label}: gas of solids fraction {phi_gas:.4f} in a cell "
            f"{' x '.join(f'{s:.4f}' for s in sides)} "
            f"({time.perf_counter() - started:.1f} s)"
        )
    with tempfile.TemporaryDirectory(prefix="oval_pack_") as tmp:
        # (frictional contacts keep the round damping: the lighter one let
        # frictional ovals ring until they jumped into deep overlaps)
        elongated = (
            getattr(shape.plugin, "orientation_columns", 0) and friction == 0.0 and not fix_rotation
        )
        family = "elongated" if elongated else "round"
        st = _Stager(
            gas,
            shape.name,
            tmp,
            d50,
            friction,
            rmsvel,
            seed,
            progress,
            recipe=RECIPES[family],
            fix_rotation=fix_rotation,
        )
        friction_start = friction
        if target_void_ratio is not None:
            target = {"kind": "void_ratio", "value": float(target_void_ratio)}
            state = _compact_to_void_ratio(st, target_void_ratio, phi_gas, chi1_tol, VOID_RATIO_TOL)
            friction = st.friction  # the starting one, put back at the end
        else:
            kind, value = (
                ("pressure", target_pressure)
                if target_pressure is not None
                else ("overlap", target_overlap or DEFAULT_TARGET_OVERLAP)
            )
            target = {"kind": kind, "value": float(value)}
            state = _compact_to_stress(st, _Target(kind, float(value)), phi_gas, chi1_tol)
        result = wrap(st.assembly, getattr(shape.plugin, "orientation_period", None))
        # the report is that of the file as written: 17 digits read back bit
        # for bit, so the text is formatted, read again and measured
        from oval_core.api import format_dfile, read_dfile

        path = Path(tmp) / "Dpack"
        path.write_text(format_dfile(result), encoding="ascii")
        result = read_dfile(path)
        result.source = f"oval pack {label}"
        report = measure(result, shape=shape.name, friction=friction, out_dir=tmp)
    warnings = []
    if report["chi1"] > chi1_tol and state["chi1"] > chi1_tol:
        warnings.append(
            f"chi1 = {report['chi1']:.2e} is above the tolerance {chi1_tol:g}: "
            "the assembly is not in near-equilibrium"
        )
    elif report["chi1"] > chi1_tol:
        warnings.append(
            f"chi1 = {report['chi1']:.2e} in a fresh run of the file (tangential "
            f"forces zero), {state['chi1']:.2e} at the end of the compaction"
        )
    if report["contacts"] == 0:
        warnings.append("the assembly is not jammed: it has no contacts and carries no stress")
    report.update(
        shape=shape.name,
        kshape=shape.kshape,
        seed=seed,
        target=target,
        friction=friction,
        friction_start=friction_start,
        friction_lowered_to=getattr(st, "lowest_friction", friction),
        rmsvel=rmsvel,
        fix_rotation=fix_rotation,
        chi1_tol=chi1_tol,
        chi1_compaction=state["chi1"],
        converged=min(report["chi1"], state["chi1"]) <= chi1_tol,
        warnings=warnings,
        wall_time=time.perf_counter() - started,
        sim_time=st.time,
        time_steps=st.cycles,
        stages=st.stage_no,
        beta=shape.beta,
        aspect=None if shape.aspect is None else (shape.aspect.low, shape.aspect.high),
    )
    return result, report


def pack(
    shape: str,
    n: int,
    *,
    sizes=None,
    aspect=None,
    beta: float | None = None,
    dim_ratio=None,
    target_void_ratio: float | None = None,
    target_pressure: float | None = None,
    target_overlap: float | None = None,
    friction: float | None = None,
    seed: int = 0,
    rmsvel: float = 0.0,
    chi1_tol: float = DEFAULT_CHI1_TOL,
    d50: float | None = 1.0,
    fix_rotation: bool = False,
    progress: Progress | None = None,
) -> tuple[Assembly, dict]:
    """A dense periodic assembly of ``n`` particles of shape plugin ``shape``.

    Parameters
    ----------
    sizes : str, SizeDistribution, array of radii or None
        The distribution of mean radii (``--size-dist`` text, see
        :func:`parse_size_dist`); None: the manual-like default (2D
        log-uniform over a ratio 3.1, 3D truncated log-normal).
    aspect : str, float, (low, high) or None
        Aspect ratios (long axis / short axis), uniform. The D-file's ratio
        column is 1/aspect for ovals (height/width, which eq. (2) bounds for
        ``beta``) and min(aspect, 1/aspect) for ellipses (minor/major); for
        ovoids it is the aspect itself, axial/transverse (Table 5's
        footnotes: oblate 0.65–1.00, prolate 1.00–1.60, mixed 0.65–1.60).
        Default for ovals, ellipses and ovoids ``uniform:1.05,1.40``.
    beta : float
        Splice angle of ovals and ovoids in degrees (D-file line 4), default 45.
    dim_ratio : sequence or str
        Side proportions of the cell (default square / cubic).
    target_void_ratio, target_pressure, target_overlap : float
        At most one. ``target_pressure``: the mean stress magnitude
        (compressive) held by the stress servo; ``target_void_ratio``: the
        cell compressed to exactly that void ratio, then relaxed;
        ``target_overlap`` (the default, 3e-4): mean overlap / D50.
    friction : float or None
        Coefficient of friction during the compaction (None or 0:
        frictionless, as the manual's samples; > 0 gives looser assemblies).
        With ``target_void_ratio`` the friction the compaction starts from
        and lowers until the void ratio is met (None: 0.5), then puts back;
        the report's ``friction_lowered_to`` is the lowest it went.
    fix_rotation : bool
        Prevent particle rotations while compacting (krotat = 1, §8.2.4):
        elongated particles then pack loosely, like circles.
    rmsvel : float
        Random velocities given at each compression stage through the gas
        (agitation, manual §14.3).
    chi1_tol : float
        Near-equilibrium tolerance on chi1.
    d50 : float or None
        The mass-median diameter the sizes are scaled to; None keeps them.
    progress : callable(str) or None
        Receives one line per stage.

    Returns
    -------
    (Assembly, dict)
        The assembly (centres in the cell, as its D-file is written) and the
        report of :func:`measure` plus ``target``, ``chi1_compaction``,
        ``converged``, ``warnings``, ``wall_time``, ``time_steps`` …

    Raises
    ------
    InputError
        For a request that cannot be met, naming the option.
    PluginError
        For an unknown shape or one pack cannot make.
    """
    sizes = _as_sizes(sizes)
    aspect = _as_aspect(aspect)
    shape_ = _load_shape(shape, aspect, beta)
    dim_ratio = _as_dim_ratio(dim_ratio, shape_.dim)
    friction = _start_friction(friction, target_void_ratio)
    _check_request(
        n,
        shape_.dim,
        target_void_ratio,
        target_pressure,
        target_overlap,
        friction,
        rmsvel,
        chi1_tol,
        d50,
    )
    default_particles = sizes.kind == "default" and aspect is None
    _check_void_ratio_range(
        shape_, target_void_ratio, friction, default_particles and not fix_rotation and not rmsvel
    )
    rng = np.random.default_rng(seed)
    radius, aspects = _draw(shape_, n, sizes, rng)
    assembly, data = _particles(shape_, rng, radius, aspects, d50)
    return _pack_drawn(
        shape_,
        assembly,
        data,
        rng,
        dim_ratio=dim_ratio,
        target_void_ratio=target_void_ratio,
        target_pressure=target_pressure,
        target_overlap=target_overlap,
        friction=friction,
        rmsvel=rmsvel,
        chi1_tol=chi1_tol,
        seed=seed,
        progress=progress,
        label=f"{shape} n={n} seed={seed}",
        fix_rotation=fix_rotation,
    )


def series(
    shape: str,
    n: int,
    count: int,
    *,
    seed: int = 0,
    sizes=None,
    aspect=None,
    d50: float | None = 1.0,
    **options,
) -> list[tuple[Assembly, dict]]:
    """``count`` assemblies with the same particles (sizes, aspect ratios),
    shuffled among the particles, and different arrangements — as the
    manual's Series_circls_1002 (§12). The particles are drawn once with
    ``seed``; member k (1-based) shuffles them, orients and places them with
    the seed sequence (seed, k). Other options as :func:`pack`.
    """
    if not isinstance(count, int | np.integer) or count < 1:
        raise InputError(f"expected a number of assemblies >= 1, got {count!r}", field="--series")
    progress = options.pop("progress", None)
    sizes = _as_sizes(sizes)
    shape_ = _load_shape(shape, _as_aspect(aspect), options.pop("beta", None))
    dim_ratio = _as_dim_ratio(options.pop("dim_ratio", None), shape_.dim)
    known = (
        "fix_rotation",
        "target_void_ratio",
        "target_pressure",
        "target_overlap",
        "friction",
        "rmsvel",
        "chi1_tol",
    )
    unknown = set(options) - set(known)
    if unknown:
        raise TypeError(f"series() got unexpected options {sorted(unknown)}")
    kw = dict(
        target_void_ratio=None,
        target_pressure=None,
        target_overlap=None,
        friction=None,
        rmsvel=0.0,
        chi1_tol=DEFAULT_CHI1_TOL,
        fix_rotation=False,
    )
    kw.update(options)
    kw["friction"] = _start_friction(kw["friction"], kw["target_void_ratio"])
    _check_request(
        n,
        shape_.dim,
        kw["target_void_ratio"],
        kw["target_pressure"],
        kw["target_overlap"],
        kw["friction"],
        kw["rmsvel"],
        kw["chi1_tol"],
        d50,
    )
    _check_void_ratio_range(
        shape_,
        kw["target_void_ratio"],
        kw["friction"],
        sizes.kind == "default" and aspect is None and not kw["fix_rotation"] and not kw["rmsvel"],
    )
    rng = np.random.default_rng(seed)
    radius, aspects = _draw(shape_, n, sizes, rng)
    # the scale that gives D50, found once, so every member has the same radii
    _, data = _particles(shape_, rng, radius, aspects, d50)
    radius = np.array(data.mean_radius, dtype=float)  # the scaled mean radii
    results = []
    for k in range(1, count + 1):
        member = np.random.default_rng([seed, k])
        order = member.permutation(n)
        assembly, data = _particles(
            shape_, member, radius[order], None if aspects is None else aspects[order], None
        )
        results.append(
            _pack_drawn(
                shape_,
                assembly,
                data,
                member,
                dim_ratio=dim_ratio,
                seed=seed,
                progress=progress,
                label=f"{shape} n={n} seed={seed} member {k}/{count}",
                **kw,
            )
        )
        results[-1][1]["member"] = k
    return results


def _as_dim_ratio(dim_ratio, dim: int) -> tuple[float, ...]:
    if dim_ratio is None or isinstance(dim_ratio, str):
        return parse_dim_ratio(dim_ratio, dim)
    return parse_dim_ratio(",".join(repr(float(x)) for x in dim_ratio), dim)


def series_paths(output: str | Path, count: int) -> list[Path]:
    """The D-files of a series: ``OUTPUT_001`` … (zero-padded to the count's width)."""
    output = Path(output)
    width = max(3, len(str(count)))
    return [output.with_name(f"{output.name}_{k:0{width}d}") for k in range(1, count + 1)]


def write_pack(path: str | Path, assembly: Assembly) -> Path:
    """Write a packed assembly as a D-file (manual §9, 1pe25.17: full precision)."""
    from oval_core.api import write_dfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_dfile(path, assembly)
    return path


def format_report(path, report: dict) -> str:
    """The Table 5 attributes of one packed file, as lines of text."""
    target = report["target"]
    lines = [
        f"{path}: {report['n']} {report['shape']} particles, seed {report['seed']}, "
        f"target {target['kind'].replace('_', ' ')} {target['value']:g}",
        f"  void ratio            {report['void_ratio']:.5f}",
        f"  solids fraction       {report['solids_fraction']:.5f}",
        f"  contacts              {report['contacts']}"
        + (f"   ({report['contact_points']} contact points)"
           if report.get("contact_points", report["contacts"]) != report["contacts"] else ""),
        f"  coordination 2C/N     {report['coordination']:.3f}",
        f"  mean overlap / D50    {report['overlap_d50']:.3e}   (D50 {report['d50']:.4f}; "
        f"max {report['max_overlap_d50']:.3e}; / Dmv {report['overlap_ratio']:.3e})",
        f"  mean stress           {report['mean_stress']:.4e}   (diagonal "
        f"{' '.join(f'{x:.4e}' for x in report['stress'])})",
        f"  chi1                  {report['chi1']:.2e}   (end of compaction "
        f"{report['chi1_compaction']:.2e}; tolerance {report['chi1_tol']:g})",
        f"  made in               {report['wall_time']:.1f} s, {report['stages']} stages, "
        f"{report['time_steps']} time steps",
    ]
    lines += [f"  warning: {w}" for w in report["warnings"]]
    return "\n".join(lines)


# ------------------------------------------------------------------ command


@click.command("pack")
@click.option(
    "--shape",
    required=True,
    metavar="NAME",
    help="Shape plugin: circle, oval, ellipse, sphere, ovoid, or a third-party shape.",
)
@click.option("-n", "n", required=True, type=int, help="Number of particles.")
@click.option(
    "--dim-ratio",
    default=None,
    metavar="X1,X2[,X3]",
    help="Side proportions of the periodic cell (default square / cubic).",
)
@click.option(
    "--size-dist",
    default=None,
    metavar="SPEC",
    help="Mean radii: default, mono, uniform:MIN,MAX, loguniform:MIN,MAX, "
    "lognormal:SIGMA[,ZMIN,ZMAX] or a file of radii; scaled to D50.",
)
@click.option(
    "--d50",
    default=1.0,
    show_default=True,
    type=float,
    help="Mass-median diameter the sizes are scaled to (0: keep them as given).",
)
@click.option(
    "--aspect",
    default=None,
    metavar="SPEC",
    help="Aspect ratios of ovals/ellipses/ovoids (ovoids: axial/transverse, oblate < 1 < "
    "prolate): uniform:MIN,MAX or one number "
    f"[default {DEFAULT_ASPECT}].",
)
@click.option(
    "--beta",
    default=None,
    type=float,
    help=f"Splice angle of ovals and ovoids, degrees (D-file line 4) [default {DEFAULT_BETA:g}].",
)
@click.option(
    "--target-void-ratio",
    type=float,
    default=None,
    metavar="E",
    help="Compress the cell to this void ratio, then relax.",
)
@click.option(
    "--target-pressure",
    type=float,
    default=None,
    metavar="P",
    help="Hold this mean stress magnitude (compressive) with the stress servo.",
)
@click.option(
    "--target-overlap",
    type=float,
    default=None,
    metavar="X",
    help=f"Mean overlap / D50 to reach [default target, {DEFAULT_TARGET_OVERLAP:g}].",
)
@click.option(
    "--friction",
    default=None,
    type=float,
    help="Friction coefficient during the compaction [default 0: frictionless]; with "
    "--target-void-ratio the friction the compaction starts from and lowers "
    f"[default {VOID_RATIO_FRICTION:g}].",
)
@click.option(
    "--rmsvel",
    default=0.0,
    show_default=True,
    type=float,
    help="Random velocities (rms) to agitate the gas while it is compressed.",
)
@click.option(
    "--chi1-tol",
    default=DEFAULT_CHI1_TOL,
    show_default=True,
    type=float,
    help="Near-equilibrium tolerance on chi1.",
)
@click.option("--seed", default=0, show_default=True, type=int, help="Random seed.")
@click.option(
    "--series",
    "count",
    default=1,
    show_default=True,
    type=int,
    metavar="K",
    help="K assemblies, same radii shuffled, different arrangements: OUTPUT_001 ...",
)
@click.option(
    "-o", "--output", required=True, type=click.Path(dir_okay=False), help="The D-file to write."
)
@click.option(
    "--fix-rotation",
    is_flag=True,
    help="Prevent particle rotations while compacting (krotat=1): looser elongated packs.",
)
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
@user_errors
def pack_command(
    shape,
    n,
    dim_ratio,
    size_dist,
    d50,
    aspect,
    beta,
    target_void_ratio,
    target_pressure,
    target_overlap,
    friction,
    rmsvel,
    chi1_tol,
    seed,
    count,
    output,
    fix_rotation,
    quiet,
) -> None:
    """Make a dense periodic assembly and write it as a D-file (manual §9, §12).

    A random non-overlapping gas is compressed isotropically without friction
    (unless --friction) until the target is met and chi1 is small. The
    attributes of the manual's Table 5 are printed.
    """

    from oval_core.api import pack as api_pack

    def progress(message: str) -> None:
        click.echo(message, err=True)

    # the Python API's oval.pack is the one implementation
    made = api_pack(shape, n, output=output, series=None if count == 1 else count,
                    size_dist=size_dist, d50=d50, aspect=aspect, beta=beta,
                    dim_ratio=dim_ratio, target_void_ratio=target_void_ratio,
                    target_pressure=target_pressure, target_overlap=target_overlap,
                    friction=friction, rmsvel=rmsvel, chi1_tol=chi1_tol, seed=seed,
                    fix_rotation=fix_rotation, progress=False if quiet else progress)  # fmt: skip
    for packed in made if isinstance(made, list) else [made]:
        click.echo(format_report(packed.path, packed.report))
