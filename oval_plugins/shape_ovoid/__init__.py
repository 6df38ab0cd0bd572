"""Ovoids (3D), kshape = 5 (manual §9.1.1, §9.2.5, Fig. 2, Fig. 6; Kuhn 2003).

An ovoid is the four-arc oval of Fig. 4 revolved about its height axis a:
transverse half-width ``w`` (D-file field 1), axial half-height
``h = ratio·w`` (field 2; oblate < 1 < prolate), the splice angle β of
D-file line 4 measured from a. With d = (w − h)/(sin β + cos β − 1), the
same closed form as the 2D oval's (README.md):

    r_torus = w − d sin β,   x_torus = d sin β   (tube radius, centre circle)
    r_cap   = h + d cos β,   y_cap   = −d cos β  (cap radius, centre on a)

both radii positive exactly when eq. (2) holds. The body frame has a along
z; the orientation is the unit quaternion of the contract. The D-file's
γ1, γ2 give a = (sin γ1 cos γ2, sin γ1 sin γ2, cos γ1) and are read in
*degrees*: §9.2.5 says radians, but OVAL's own samples hold γ1 in
[2°, 179°] and γ2 in [−180°, 180°] (mean sin γ1 = π/4: isotropic axes),
§10.7.2 writes them in degrees, and only this reading reproduces Table 5's
coordination numbers (tests/test_ovoid_samples.py).
"""

from __future__ import annotations

import math

import numpy as np

from oval_core.api import InputError, ShapeData, ShapePlugin, hookimpl
from oval_plugins.shape_ovoid import kernels as k

#: a radius beyond this many particle sizes would be a flat cap or a
#: cylindrical side: not strictly convex (§9.1.1), refused
FLAT_RADIUS = 1.0e6


def ratio_bounds(beta_degrees: float) -> tuple[float, float]:
    """The open interval of axial/transverse ratios eq. (2) allows for β
    (degrees): tan(β/2) < α < tan(45° + β/2)."""
    beta = math.radians(float(beta_degrees))
    upper = math.inf if beta_degrees >= 90.0 else math.tan(0.25 * math.pi + 0.5 * beta)
    return math.tan(0.5 * beta), upper


def meridian(half_width, ratio, beta_degrees: float) -> dict[str, np.ndarray]:
    """Cap and torus of each ovoid (arrays): ``r_cap``, ``y_cap``,
    ``r_torus``, ``x_torus``, ``half_height``."""
    w = np.atleast_1d(np.asarray(half_width, dtype=np.float64))
    h = np.atleast_1d(np.asarray(ratio, dtype=np.float64)) * w
    beta = math.radians(float(beta_degrees))
    s, c = math.sin(beta), math.cos(beta)
    # sin β + cos β − 1 without cancellation at small β
    den = s - 2.0 * math.sin(0.5 * beta) ** 2
    d = (w - h) / den
    return {
        "r_torus": w - d * s,
        "x_torus": d * s,
        "r_cap": h + d * c,
        "y_cap": -d * c,
        "half_height": h,
    }


_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)


def volume_and_inertia(half_width, ratio, beta_degrees: float):
    """Exact volume and principal moments of inertia per mass (transverse,
    axial) of each ovoid.

    The solid of revolution of the meridian ρ(z): V = ∫πρ² dz,
    I_axial = ∫(π/2)ρ⁴ dz, I_transverse = ∫(π/4 ρ⁴ + πρ² z²) dz, over each
    arc parametrised by its normal's angle φ from a (cap: ρ = r sin φ,
    z = y + r cos φ; torus: ρ = x + r sin φ, z = r cos φ; dz = −r sin φ dφ).
    The integrands are trigonometric polynomials of degree ≤ 7 over less
    than a quarter turn: 24-point Gauss–Legendre is exact to rounding.
    """
    geo = meridian(half_width, ratio, beta_degrees)
    beta = math.radians(float(beta_degrees))

    def integrals(lo, hi, rho_of, z_of, radius):
        half = 0.5 * (hi - lo)
        phi = 0.5 * (hi + lo) + half * _NODES
        out = []
        for f in ("v", "a", "t"):
            rho = rho_of(phi[None, :])
            z = z_of(phi[None, :])
            jac = radius[:, None] * np.sin(phi)[None, :] * half
            if f == "v":
                value = math.pi * rho**2
            elif f == "a":
                value = 0.5 * math.pi * rho**4
            else:
                value = 0.25 * math.pi * rho**4 + math.pi * rho**2 * z**2
            out.append((value * jac * _WEIGHTS).sum(axis=1))
        return np.array(out)

    rc, yc = geo["r_cap"][:, None], geo["y_cap"][:, None]
    rt, xt = geo["r_torus"][:, None], geo["x_torus"][:, None]
    cap = integrals(0.0, beta, lambda p: rc * np.sin(p), lambda p: yc + rc * np.cos(p),
                    geo["r_cap"])  # fmt: skip
    torus = integrals(beta, 0.5 * math.pi, lambda p: xt + rt * np.sin(p),
                      lambda p: rt * np.cos(p), geo["r_torus"])  # fmt: skip
    volume, axial, transverse = 2.0 * (cap + torus)  # the upper half, twice
    return volume, transverse / volume, axial / volume


def axis_quaternion(gamma1, gamma2) -> np.ndarray:
    """Unit quaternions (n, 4) turning body z to a = (sin γ1 cos γ2,
    sin γ1 sin γ2, cos γ1): a turn γ1 about y, then γ2 about z (radians)."""
    c1, s1 = np.cos(0.5 * gamma1), np.sin(0.5 * gamma1)
    c2, s2 = np.cos(0.5 * gamma2), np.sin(0.5 * gamma2)
    # (c2, 0, 0, s2) ⊗ (c1, 0, s1, 0)
    return np.column_stack([c2 * c1, -s2 * s1, c2 * s1, s2 * c1])


def axis_angles(orient) -> tuple[np.ndarray, np.ndarray]:
    """γ1 ∈ [0, π] and γ2 ∈ (−π, π] of each body's axis (radians)."""
    q = np.asarray(orient, dtype=np.float64)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    return np.arctan2(np.hypot(ax, ay), az), np.arctan2(ay, ax)


class Ovoid(ShapePlugin):
    name = "ovoid"
    kshape = 5
    dim = 3
    kernel_module = "oval_plugins.shape_ovoid.kernels"
    # aspherical bodies need their own integrator (rotation.py)
    rotation = "oval_plugins.shape_ovoid.rotation:rotate_ovoid"
    #: each pair's last normal, the warm start of its solve, whether it was a
    #: contact's, and what that solve spent (kernels.GEOMETRY_HISTORY)
    geometry_history = k.GEOMETRY_HISTORY
    dfile_columns = 7
    orientation_columns = 2
    label = "Ovoid, 3D particles"
    #: ``ixact`` (change log §22.8: "exactly integrating the kinetics of ovoid
    #: particles"): no RunFile line holds it (§8 lists none), so a TOML scene
    #: gives it as ``[plugin_params."shape.ovoid"] ixact = 1``. 1 is what oval
    #: always does (rotation.py); 0, OVAL's inexact integration, is warned of
    #: and ignored (:meth:`oval_run_start`)
    declared_parameters = {
        "ixact": (lambda value: value in (0, 1), "0 or 1: whether to integrate the ovoids' "
                  "rotation exactly (oval always does)"),
    }  # fmt: skip

    def validate(self, assembly) -> None:
        """0 < β < 90° (line 4), positive half-widths, ratios inside eq. (2)."""
        beta = assembly.beta
        if beta is None or not (0.0 < float(beta) < 90.0):
            raise InputError(
                f"expected the splice angle in degrees, 0 < beta < 90 for ovoids (at 90° the "
                f"side is a cylinder, not strictly convex, §9.1.1), got {beta!r}",
                file=assembly.source, line=4, field="beta",
            )  # fmt: skip
        params = np.asarray(assembly.shape_params, dtype=np.float64)
        lines = assembly.lines

        def refuse(p, message, field):
            line = int(lines[p]) if lines is not None else None
            raise InputError(f"particle {p + 1}: {message}", file=assembly.source, line=line,
                             field=field)  # fmt: skip

        bad = np.flatnonzero(~(params[:, 0] > 0))
        if bad.size:
            p = int(bad[0])
            refuse(p, f"the half-width must be positive, got {float(params[p, 0])!r}", "half-width")
        lower, upper = ratio_bounds(float(beta))
        ratio = params[:, 1]
        bad = np.flatnonzero(~((ratio > lower) & (ratio < upper)))
        if bad.size:
            p = int(bad[0])
            refuse(p, f"the axial/transverse ratio {float(ratio[p])!r} is outside the range "
                   f"{lower:.6g} < ratio < {upper:.6g} that eq. (2) allows for beta = {beta:g}°",
                   "ratio")  # fmt: skip
        geo = meridian(params[:, 0], ratio, float(beta))
        size = np.maximum(params[:, 0], geo["half_height"])
        flat = ~(np.maximum(geo["r_cap"], geo["r_torus"]) < FLAT_RADIUS * size)
        if np.any(flat):
            p = int(np.flatnonzero(flat)[0])
            refuse(p, f"the ratio {float(ratio[p])!r} is so close to eq. (2)'s bound for beta = "
                   f"{beta:g}° that a cap or the torus is flat", "ratio")  # fmt: skip

    def build(self, assembly) -> ShapeData:
        self.validate(assembly)
        shape = np.asarray(assembly.shape_params, dtype=np.float64)
        w = np.ascontiguousarray(shape[:, 0])
        ratio = np.ascontiguousarray(shape[:, 1])
        beta = float(assembly.beta)
        geo = meridian(w, ratio, beta)
        h = geo["half_height"]
        n = w.size
        params = np.zeros((n, k.N_PARAMS))
        params[:, k.P_HALF_WIDTH] = w
        params[:, k.P_RATIO] = ratio
        params[:, k.P_R_CAP] = geo["r_cap"]
        params[:, k.P_Y_CAP] = geo["y_cap"]
        params[:, k.P_R_TORUS] = geo["r_torus"]
        params[:, k.P_X_TORUS] = geo["x_torus"]
        params[:, k.P_COS_BETA] = math.cos(math.radians(beta))
        params[:, k.P_BOUND] = np.maximum(w, h)
        params[:, k.P_R_MIN] = np.minimum(geo["r_cap"], geo["r_torus"])
        params[:, k.P_HALF_HEIGHT] = h
        params[:, k.P_INV_R_CAP] = 1.0 / geo["r_cap"]
        params[:, k.P_INV_R_TORUS] = 1.0 / geo["r_torus"]
        gamma = np.radians(np.asarray(assembly.orientations, dtype=np.float64).reshape(n, -1))
        if gamma.shape[1] == 2:
            orient = axis_quaternion(gamma[:, 0], gamma[:, 1])
        else:  # an assembly without orientation columns: axes along z
            orient = np.zeros((n, 4))
            orient[:, 0] = 1.0
        volume, transverse, axial = volume_and_inertia(w, ratio, beta)
        return ShapeData(
            params=params,
            orient=np.ascontiguousarray(orient),
            bound_radius=np.maximum(w, h),
            volume=volume,
            inertia_per_mass=np.column_stack([transverse, transverse, axial]),
            mean_radius=(h + 2.0 * w) / 3.0,  # (height + 2·width)/6, manual §12
        )

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """Half-width, ratio, x1, x2, x3, γ1, γ2 (degrees) per particle (§9.2.5)."""
        gamma1, gamma2 = axis_angles(orient)
        return np.column_stack([data.params[:, k.P_HALF_WIDTH], data.params[:, k.P_RATIO],
                                positions[:, :3], np.degrees(gamma1),
                                np.degrees(gamma2)])  # fmt: skip

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """Transverse half-width and axial/transverse ratio (§10.7.2 fields 1, 2)."""
        return np.column_stack([data.params[:, k.P_HALF_WIDTH], data.params[:, k.P_RATIO]])

    @hookimpl(tryfirst=True)
    def oval_run_start(self, run) -> None:
        """Warn, before the screen prints the start summary, that ``ixact = 0``
        is not acted on: oval has only the exact integrator (rotation.py)."""
        if run.shape is not self:
            return
        ixact = run.scene.plugin_params.get("shape.ovoid", {}).get("ixact", 1)
        if ixact == 0:
            run.warnings.append(
                'Warning: plugin_params."shape.ovoid".ixact = 0 asks for an inexact integration '
                "of the ovoids' rotation, which oval reads but does not act on; it is ignored: "
                "ovoids are always integrated exactly (rotate_ovoid, change log §22.8)."
            )

    # ------------------------------------------------------- the sweep column
    @hookimpl(tryfirst=True)
    def oval_output(self, run, record: dict) -> None:
        """OVAL's ``sweep`` (§11): mean Newton sweeps per torus–torus contact,
        over the contacts now touching, as the step kernel's last solve of
        each spent them (its geometry history keeps the count: the first
        output's are the cold starts of the run's first evaluation, later
        ones warm started from the step before). ``extra`` (the A-file's
        extra columns) gets ``sweep`` too, ``torus_contacts`` and
        ``sweep_capped``, the contacts where a torus–torus start hit the
        sweep cap."""
        if run.shape is not self or run.geometry_column < 0:
            return
        count = run.n_candidates
        first = run.geometry_column
        sweeps, kind, capped = (run.hist[:count, first + c] for c in (k.H_SWEEPS, k.H_KIND,
                                                                      k.H_CAPPED))  # fmt: skip
        now = run.cflag[:count] != 0  # touching at the present positions
        torus = now & (kind == 3)
        n_torus = int(np.count_nonzero(torus))
        record["sweep"] = float(sweeps[torus].sum()) / n_torus if n_torus else 0.0
        record.setdefault("extra", {})
        record["extra"]["sweep"] = record["sweep"]
        record["extra"]["torus_contacts"] = n_torus
        record["extra"]["sweep_capped"] = int(np.count_nonzero(now & (kind > 0) & (capped > 0)))

    # ------------------------------------------------------- what oval pack asks
    elongated = True
    has_splice_angle = True

    @staticmethod
    def ratio_bounds(beta_degrees: float) -> tuple[float, float]:
        return ratio_bounds(beta_degrees)

    def pack_columns(self, rng, mean_radius: np.ndarray, aspect: np.ndarray):
        """D-file columns (half-width, ratio) and (γ1, γ2) in degrees for the
        mean radii: the ratio is the aspect ratio itself (axial/transverse,
        Table 5's footnotes: oblate < 1 < prolate), the mean radius is
        (h + 2w)/3 (§12), the axes isotropic (cos γ1 uniform in [−1, 1])."""
        n = mean_radius.size
        ratio = np.asarray(aspect, dtype=np.float64).reshape(n)
        half_width = 3.0 * mean_radius / (ratio + 2.0)
        gamma1 = np.degrees(np.arccos(rng.uniform(-1.0, 1.0, n)))
        gamma2 = rng.uniform(-180.0, 180.0, n)
        return np.column_stack([half_width, ratio]), np.column_stack([gamma1, gamma2])

    def check_pack_aspect(self, low: float, high: float, beta: float | None) -> None:
        """Refuse aspect ratios low..high outside eq. (2) for β (``--aspect``)."""
        lower, upper = ratio_bounds(45.0 if beta is None else beta)
        if not (lower < low and high < upper):
            raise InputError(
                f"aspect ratios {low:g}..{high:g} are outside the range {lower:.6g} < ratio < "
                f"{upper:.6g} that eq. (2) allows for beta = {beta:g}°; change --aspect or --beta",
                field="--aspect",
            )


plugin = Ovoid()
