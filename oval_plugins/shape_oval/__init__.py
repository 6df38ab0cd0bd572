"""Ovals of four circular arcs (2D), kshape = 2 (manual §9.1.4, §9.2.2, Fig. 4).

The geometry (README.md derives it): half-width ``a`` along the body axis
e = (cos θ, sin θ), half-height ``h = α a`` along f = (−sin θ, cos θ), and
the splice angle β of D-file line 4 measured from the *height* axis: the
normal at each of the four splice points makes the angle β with ±f. The two
arcs crossing the height axis each subtend 2β, the two crossing the width
axis 2(90° − β). C¹ at the splices gives, with d = r_side − r_end,

    d = (a − h) / (sin β + cos β − 1),  r_end = a − d sin β,  r_side = h + d cos β,

and both radii are positive exactly when eq. (2) holds,
(1 − cos β)/sin β < α < cos β/(1 − sin β).
"""

from __future__ import annotations

import math

import numpy as np

from oval_core.api import InputError, ShapeData, ShapePlugin
from oval_plugins.shape_oval import kernels as k

#: an arc whose radius exceeds this many particle sizes is treated as a
#: straight segment (β within ~1e-7 rad of 0° or 90°; exactly flat at β = 90°)
FLAT_RADIUS = 1.0e8


def ratio_bounds(beta_degrees: float) -> tuple[float, float]:
    """The open interval of height/width ratios that eq. (2) allows for β (degrees):
    (1 − cos β)/sin β < α < cos β/(1 − sin β), i.e. tan(β/2) < α < tan(45° + β/2)."""
    beta = float(beta_degrees)
    s, c = sin_cos(beta)
    lower = math.tan(math.radians(0.5 * beta)) if beta <= 45.0 else (1.0 - c) / s
    upper = math.inf if c == 0.0 else (1.0 + s) / c  # = cos β/(1 − sin β)
    return lower, upper


def sin_cos(beta_degrees: float) -> tuple[float, float]:
    """sin β and cos β, accurate to the last bit near 0° and 90° too."""
    if beta_degrees <= 45.0:
        beta = math.radians(beta_degrees)
        return math.sin(beta), math.cos(beta)
    complement = math.radians(90.0 - beta_degrees)
    return math.cos(complement), math.sin(complement)


def _splice_denominator(beta_degrees: float) -> float:
    """sin β + cos β − 1 without cancellation near 0° and 90°."""
    small = beta_degrees if beta_degrees <= 45.0 else 90.0 - beta_degrees
    small = math.radians(small)
    return math.sin(small) - 2.0 * math.sin(0.5 * small) ** 2


def arc_geometry(half_width, ratio, beta_degrees: float) -> dict[str, np.ndarray]:
    """Radii, centre offsets and spans of the four arcs (arrays, one per particle).

    Keys: ``r_end``, ``r_side`` (radii of the arcs crossing the width and the
    height axis; ``inf`` for a flat side), ``x_end``, ``y_side`` (signed
    centre of the +e and +f arcs on their axes), ``half_height``, ``flat``
    (0 none, 1 end arcs flat, 2 side arcs flat), ``flat_half`` (half-length
    of a flat side).
    """
    a = np.atleast_1d(np.asarray(half_width, dtype=np.float64))
    alpha = np.atleast_1d(np.asarray(ratio, dtype=np.float64))
    h = alpha * a
    beta = float(beta_degrees)
    s, c = sin_cos(beta)
    den = _splice_denominator(beta)
    round_ = a == h
    if den != 0.0:
        d = np.where(round_, 0.0, (a - h) / den)
        r_end = a - d * s
        r_side = h + (a - h) * (c / den)
    else:  # β = 90°: the end arcs are flat (r_end infinite), the side arcs have radius a
        r_end = np.where(round_, a, np.inf)
        r_side = a.copy()
    x_end = a - r_end
    y_side = h - r_side
    size = np.maximum(a, h)
    flat = np.zeros_like(a)
    flat[~(r_end < FLAT_RADIUS * size)] = 1.0
    flat[~(r_side < FLAT_RADIUS * size)] = 2.0
    # a flat side runs between the two splice points next to it
    flat_half = np.zeros_like(a)
    end_flat = flat == 1.0
    side_flat = flat == 2.0
    flat_half[end_flat] = np.abs(y_side[end_flat] + r_side[end_flat] * c)
    flat_half[side_flat] = np.abs(x_end[side_flat] + r_end[side_flat] * s)
    r_end = np.where(flat == 1.0, np.inf, r_end)
    r_side = np.where(flat == 2.0, np.inf, r_side)
    return {
        "r_end": r_end,
        "r_side": r_side,
        "x_end": np.where(flat == 1.0, 0.0, x_end),
        "y_side": np.where(flat == 2.0, 0.0, y_side),
        "half_height": h,
        "flat": flat,
        "flat_half": flat_half,
    }


def area_and_polar_moment(half_width, ratio, beta_degrees: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact area and centroidal polar moment of area of each oval.

    Green's theorem over the boundary: A = ½∮(x dy − y dx) in closed form
    per arc; J = ∫∫(x² + y²) dA = ⅓∮(x³ dy − y³ dx) by 24-point
    Gauss–Legendre on each arc (the integrand is a trigonometric polynomial
    of degree 4 over at most a quarter turn: exact to rounding). A flat side
    contributes in closed form.
    """
    a = np.atleast_1d(np.asarray(half_width, dtype=np.float64))
    geo = arc_geometry(a, ratio, beta_degrees)
    h = geo["half_height"]
    phi = math.radians(90.0 - beta_degrees)  # the splice normal, from the width axis
    nodes, weights = np.polynomial.legendre.leggauss(24)

    def arc_terms(cx, cy, r, t0, t1):
        """Contributions of an arc (centre, radius, angles t0..t1) to A and J."""
        area = 0.5 * (r**2 * (t1 - t0) + r * (cx * (np.sin(t1) - np.sin(t0))
                                              - cy * (np.cos(t1) - np.cos(t0))))  # fmt: skip
        half = 0.5 * (t1 - t0)
        t = (0.5 * (t0 + t1))[..., None] + half[..., None] * nodes
        x = cx[..., None] + r[..., None] * np.cos(t)
        y = cy[..., None] + r[..., None] * np.sin(t)
        integrand = (x**3 * np.cos(t) + y**3 * np.sin(t)) * r[..., None]
        moment = (integrand * weights).sum(axis=-1) * half / 3.0
        return area, moment

    zero = np.zeros_like(a)
    flat = geo["flat"]
    area = zero.copy()
    moment = zero.copy()
    curved_end = flat != 1.0
    curved_side = flat != 2.0
    # first quadrant: the end arc from the width axis up to the splice
    # (normal angles 0..φ), then the side arc up to the height axis (φ..90°)
    r_end = np.where(curved_end, geo["r_end"], 1.0)
    ea, em = arc_terms(geo["x_end"], zero, r_end, zero, zero + phi)
    area += np.where(curved_end, ea, 0.0)
    moment += np.where(curved_end, em, 0.0)
    r_side = np.where(curved_side, geo["r_side"], 1.0)
    sa, sm = arc_terms(zero, geo["y_side"], r_side, zero + phi, zero + 0.5 * math.pi)
    area += np.where(curved_side, sa, 0.0)
    moment += np.where(curved_side, sm, 0.0)
    # a flat side x = a, 0 <= y <= L (end flat) or y = h, 0 <= x <= L (side flat):
    # ½∮(x dy − y dx) = ½ a L and ⅓∮(x³ dy − y³ dx) = ⅓ a³ L (or h for a)
    length = geo["flat_half"]
    area += np.where(flat == 1.0, 0.5 * a * length, 0.0)
    moment += np.where(flat == 1.0, a**3 * length / 3.0, 0.0)
    area += np.where(flat == 2.0, 0.5 * h * length, 0.0)
    moment += np.where(flat == 2.0, h**3 * length / 3.0, 0.0)
    return 4.0 * area, 4.0 * moment


class Oval(ShapePlugin):
    name = "oval"
    kshape = 2
    dim = 2
    kernel_module = "oval_plugins.shape_oval.kernels"
    rotation = "planar"
    dfile_columns = 5
    orientation_columns = 1
    label = "Oval, 2D particles"

    def validate(self, assembly) -> None:
        """β in (0, 90] (line 4), positive half-widths, ratios inside eq. (2)."""
        beta = assembly.beta
        if beta is None or not (0.0 < float(beta) <= 90.0):
            raise InputError(
                f"expected the splice angle in degrees, 0 < beta <= 90, got {beta!r}",
                file=assembly.source,
                line=4,
                field="beta",
            )
        params = np.asarray(assembly.shape_params, dtype=np.float64)
        lines = assembly.lines

        def line_of(p):
            return int(lines[p]) if lines is not None else None

        bad = np.flatnonzero(~(params[:, 0] > 0))
        if bad.size:
            p = int(bad[0])
            raise InputError(
                f"particle {p + 1}: the half-width must be positive, got {params[p, 0]!r}",
                file=assembly.source,
                line=line_of(p),
                field="half-width",
            )
        lower, upper = ratio_bounds(float(beta))
        ratio = params[:, 1]
        bad = np.flatnonzero(~((ratio > lower) & (ratio < upper)))
        if bad.size:
            p = int(bad[0])
            raise InputError(
                f"particle {p + 1}: the height/width ratio {float(ratio[p]):g} is outside the "
                "range "
                f"{lower:.6g} < ratio < {upper:.6g} that eq. (2) allows for beta = {beta:g}°",
                file=assembly.source,
                line=line_of(p),
                field="ratio",
            )

    def build(self, assembly) -> ShapeData:
        self.validate(assembly)
        shape = np.asarray(assembly.shape_params, dtype=np.float64)
        a = np.ascontiguousarray(shape[:, 0])
        alpha = np.ascontiguousarray(shape[:, 1])
        n = a.size
        beta = float(assembly.beta)
        geo = arc_geometry(a, alpha, beta)
        flat = geo["flat"]
        params = np.zeros((n, k.N_PARAMS))
        params[:, k.P_HALF_WIDTH] = a
        params[:, k.P_RATIO] = alpha
        params[:, k.P_R_END] = np.where(flat == 1.0, 0.0, geo["r_end"])
        params[:, k.P_R_SIDE] = np.where(flat == 2.0, 0.0, geo["r_side"])
        params[:, k.P_X_END] = geo["x_end"]
        params[:, k.P_Y_SIDE] = geo["y_side"]
        sin_beta, cos_beta = sin_cos(beta)
        params[:, k.P_COS_END] = sin_beta
        params[:, k.P_COS_SIDE] = cos_beta
        params[:, k.P_FLAT] = flat
        params[:, k.P_HALF_HEIGHT] = geo["half_height"]
        params[:, k.P_FLAT_HALF] = geo["flat_half"]
        params[:, k.P_R_MIN] = np.minimum(geo["r_end"], geo["r_side"])
        params[:, k.P_BOUND] = np.maximum(a, geo["half_height"])
        orient = np.zeros((n, 4))
        orient[:, 0] = np.radians(np.asarray(assembly.orientations, dtype=np.float64)[:, 0])
        orient[:, 1] = np.cos(orient[:, 0])  # the kernel reads cos θ, sin θ here; the
        orient[:, 2] = np.sin(orient[:, 0])  # core's planar integrator keeps them current
        area, polar = area_and_polar_moment(a, alpha, beta)
        inertia = np.zeros((n, 3))
        inertia[:, 2] = polar / area
        h = geo["half_height"]
        return ShapeData(
            params=params,
            orient=orient,
            bound_radius=np.maximum(a, h),
            volume=area,
            inertia_per_mass=inertia,
            mean_radius=0.5 * (a + h),  # (height + width)/4, manual §12
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """Half-width, ratio, x1, x2, θ (degrees) per particle (§9.2.2)."""
        return np.column_stack([data.params[:, k.P_HALF_WIDTH], data.params[:, k.P_RATIO],
                                positions[:, 0], positions[:, 1],
                                np.degrees(orient[:, 0])])  # fmt: skip

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """Half-width and aspect ratio (height/width) as the Fb-file lists them (§10.6.2)."""
        return np.column_stack([data.params[:, k.P_HALF_WIDTH], data.params[:, k.P_RATIO]])

    # ------------------------------------------------------- what oval pack asks
    #: pack draws an aspect ratio per particle, and the D-file has line 4 (β)
    elongated = True
    has_splice_angle = True
    #: an oval turned by 180° is the same oval: pack keeps θ in [0°, 180°)
    orientation_period = 180.0

    @staticmethod
    def ratio_bounds(beta_degrees: float) -> tuple[float, float]:
        """The open interval of height/width ratios eq. (2) allows for β (degrees)."""
        return ratio_bounds(beta_degrees)

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect: np.ndarray):
        """D-file columns (half-width, height/width) and θ (degrees) for the mean radii.

        The width is the long axis, as in OVAL's samples: height/width =
        1/aspect; the mean radius is (a + ratio·a)/2 (§12); θ is uniform in
        [0°, 180°) (§9.2.2, Fig. 5)."""
        n = mean_radius.size
        theta = 180.0 * rng.random(n)
        ratio = 1.0 / aspect
        half_width = 2.0 * mean_radius / (1.0 + ratio)
        return np.column_stack([half_width, ratio]), theta.reshape(n, 1)

    def check_pack_aspect(self, low: float, high: float, beta: float) -> None:
        """Refuse aspect ratios low..high whose height/width ratios 1/aspect
        fall outside eq. (2) for β (``oval pack --aspect``)."""
        lower, upper = ratio_bounds(beta)
        if not (lower < 1.0 / high and 1.0 / low < upper):
            raise InputError(
                f"aspect ratios {low:g}..{high:g} give height/width ratios "
                f"{1 / high:.6g}..{1 / low:.6g}, outside the range "
                f"{lower:.6g} < ratio < {upper:.6g} that eq. (2) allows for beta = {beta:g}°; "
                "change --aspect or --beta",
                field="--aspect",
            )

    # ------------------------------------------------------- what the plots ask
    def outline(self, columns, beta: float, scale: float) -> tuple:
        """The outline to draw, in the body frame, lengths × ``scale``:
        ``("arcs", points, radii)`` — the four tangent arcs (§9.2.2, Fig. 4),
        counter-clockwise from the splice point P1, arc k from point k to
        point k + 1 — or an ellipse/circle where the arcs degenerate (β at 0°
        or 90°). ``columns`` are the Fb columns (half-width, height/width)."""
        a = float(columns[0]) * scale
        ratio = float(columns[1])
        if ratio == 1.0:
            return ("circle", a)
        h = ratio * a
        b = math.radians(beta)
        den = math.sin(b) + math.cos(b) - 1.0
        if abs(den) >= 1e-9:
            d = (a - h) / den
            r_end = a - d * math.sin(b)
            r_side = h + d * math.cos(b)
            if r_end > 0 and r_side > 0:
                px = (a - r_end) + r_end * math.sin(b)
                py = r_end * math.cos(b)
                points = ((px, py), (-px, py), (-px, -py), (px, -py))
                return ("arcs", points, (r_side, r_end, r_side, r_end))
        return ("ellipse", a, a * ratio)


plugin = Oval()
