"""The physics plugins' contracts: base classes and the kernel stages they fill.

A time step is a fixed sequence of stages (:mod:`oval_core.kernels.step`):

1. **pair contacts** — for each candidate pair, the boundary plugin's
   ``branch_vector`` (which image of j), the shape plugin's
   ``pair_contact`` (where and how deep), the contact plugin's
   ``contact_force`` (what force);
2. **boundary interactions** — the boundary plugin's
   ``boundary_interactions`` (walls, membranes, platens; nothing for
   periodic sides);
3. **body forces** — a body-force plugin's ``body_forces`` (gravity), or
   nothing at all when the scene selects none;
4. **control** — the control plugin's ``cell_rate`` (Ḟ from the rates and
   the stress targets);
5. **integration** — translation in the core, rotation by the integrator
   the shape names;
6. **accounting** — energies, balance measures, guards (the core).

Each plugin hands the core the import path of a *kernel module* holding
``@numba.njit`` functions of the names below; :mod:`oval_core.compose`
imports them into one generated module per scene, so numba inlines them
and a stage the scene does not select compiles to nothing. Vectors are 3
floats (z = 0 in 2D). The state bundles (``particles``, ``contacts``,
``cell``) are the named tuples of :mod:`oval_core.kernels.state`.

Shape — ``pair_contact(params, orient, i, j, bx, by, bz)``
    ``params`` is the (n, P) shape-parameter block, ``orient`` the (n, 4)
    orientation block (2D: θ, cos θ, sin θ; 3D: the unit quaternion w, x,
    y, z), ``b`` the branch vector from the centre of i to the centre of
    j's image. Returns ``(touching, overlap, nx, ny, nz, aix, aiy, aiz,
    ajx, ajy, ajz, rcurv)``: ``n`` the unit contact normal, outward from i;
    ``a_i``/``a_j`` the arms from each centre to the contact point;
    ``rcurv`` the effective radius of curvature (for Hertz); ``overlap`` > 0
    when touching (the approach of the surfaces along ``n``).

Shape, with per-contact geometry history — ``pair_contact_history(params,
orient, i, j, bx, by, bz, hist, e, column)``
    For a shape whose ``geometry_history`` is G > 0: the same tuple as
    ``pair_contact``, with the contact's own columns ``hist[e, column:column
    + G]`` of the history block to read and update in place (e.g. a warm
    start of an iteration). The core clears them when the contact opens and
    a new contact starts with zeros; restart files carry them. Shapes that
    declare none compile exactly as without it.

Shape, with several contact points per pair — ``pair_contact_point(params,
orient, i, j, bx, by, bz, point)``
    For a shape whose ``contact_points`` is K > 1 (flat sides: two points
    where two sides lie against each other): point ``point`` (0 ≤ point < K)
    of the pair, the same 12-tuple as ``pair_contact``, ``touching`` False
    for a point not in contact now. Each point is a contact of its own: its
    own history row, flag, force, stress and energy, and its own row in
    F-files (the pair repeated, in point order). A point must keep its
    identity while it lasts (the same end of the same side), since its
    tangential history is carried from step to step. The kernel calls it
    instead of ``pair_contact``; a one-point shape's kernel is unchanged.
    Not combined with a contact model's reach or a ``geometry_history``; a
    wall contact stays one point per particle and wall.

Shape, against a rigid wall — ``wall_contact(params, orient, i, nx, ny, nz,
distance)``
    ``n`` is the wall's unit normal pointing into the assembly and
    ``distance`` the signed distance of i's centre from the wall along it.
    Returns ``(touching, overlap, ax, ay, az, rcurv)``: the penetration of
    the particle's surface through the wall (its support distance along
    −n less ``distance``), the arm from the centre to the contact point on
    the wall, and the particle's radius of curvature there. Needed only by
    scenes with walls (``boundary.rigid_flat``); a shape without it is
    refused with its name.

Contact model — ``contact_force(overlap, rcurv, mass_i, mass_j, vn, vtx,
vty, vtz, nx, ny, nz, hist, e, dt, mparams)``
    ``v`` is the velocity of j's contact point relative to i's (normal part
    ``vn``, tangential part ``vt``), ``hist`` the (m, H) history block with
    row ``e`` for this contact (update it in place), ``mparams`` the model's
    float parameters. Returns ``(fn, ftx, fty, ftz, sliding, energy, dslide,
    dvisc, kn, kt, fvisc)``: the normal force magnitude (positive in
    compression; the force on j is ``fn·n + ft``), the tangential force on
    j, 1 if sliding, the elastic energy stored, the energy dissipated this
    step by sliding and by contact damping, the normal and tangential
    stiffnesses at this state (for the stress servo), and the magnitude of
    the contact-damping force (for chi3). ``reset_history(hist, e)`` clears
    a row when a contact opens. A model whose ``reach(mparams)`` is positive
    is also called for pairs apart by a gap up to the reach, with
    ``overlap = −gap`` (the shape's ``pair_gap`` gives that geometry); ``fn``
    may then be negative (tension) and ``energy`` negative too.

Shape, across a gap — ``pair_gap(params, orient, i, j, bx, by, bz)``
    The same 12-tuple as ``pair_contact`` for any pair, touching or not: when
    apart, ``touching`` is False and ``overlap`` is minus the gap along the
    normal, with the normal, arms and ``rcurv`` of the closest points. Needed
    only by a scene whose contact model declares a reach; a shape without it
    is refused there, naming both plugins.

Boundary — ``branch_vector(dx, dy, dz, kx, ky, kz, hcell, dim)`` and
``boundary_interactions(particles, cell, bparams, dt, record)``
    ``d`` is x_j − x_i, ``k`` the candidate's integer image shift, ``hcell``
    the present cell matrix H = F·H0 as a 9-tuple (row by row) and ``dim``
    the scene's dimension (a compile-time constant); returns the branch
    vector ``(bx, by, bz)`` from i to that image of j. The second adds the
    boundary's forces and torques to ``particles.force``/``torque`` and its
    part of the stress to ``cell.stress`` (not yet divided by the volume);
    it returns the number of boundary contacts. A boundary with rigid walls
    (``walls = True``) also gives ``wall_planes(hcell, bparams, plane)``,
    which writes each wall's point and inward unit normal into the (w, 6)
    ``plane`` for the present cell; the core's wall stage then touches every
    particle against them with the shape's ``wall_contact``.

Body force — ``body_forces(particles, cell, fparams, dt)``
    Writes each particle's body force into ``particles.body`` (n, 3). The
    core adds it to the contact forces and books its work at the mid-step
    velocities (for the energy balance and the runaway-energy guard). A
    scene without a body-force plugin skips the stage at compile time.

Control — ``cell_rate(stress, stiff, F, Fdot, ctrl_mask, ctrl_rate, target,
cparams, dt, dim)``
    Sets ``Fdot`` for the next deformation from the rates ``ctrl_rate``
    (components in the order 11, 22, 33, 12, 13, 23), the mask of
    stress-controlled components and their ``target`` (6 targets, then 6
    words of controller state); ``stiff`` is the assembly's affine
    stiffness per component when the plugin's ``needs_stiffness`` is true.
    Returns psi, the relative stress-control error (§10.3.8).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from oval_core.errors import InputError, PluginError

__all__ = ["ShapeData", "ShapePlugin", "DFileLayout", "ContactPlugin", "BoundaryPlugin",
           "ControlPlugin", "BodyForcePlugin"]  # fmt: skip


@dataclass
class ShapeData:
    """Per-particle data a shape plugin builds from a StartFile.

    ``params`` (n, P) is what the kernels read; ``orient`` (n, 4);
    ``bound_radius`` (n,) the radius of a circle/sphere enclosing the
    particle (for the neighbour search); ``volume`` (n,) area in 2D (unit
    thickness); ``inertia_per_mass`` (n, 3) principal moments of inertia
    divided by mass (body frame; 2D uses component 2); ``mean_radius`` (n,)
    the size that D50 and chi2 use.
    """

    params: np.ndarray
    orient: np.ndarray
    bound_radius: np.ndarray
    volume: np.ndarray
    inertia_per_mass: np.ndarray
    mean_radius: np.ndarray


@dataclass(frozen=True)
class DFileLayout:
    """How a shape's particles are written in a D-file (manual §9.2), from
    the shape plugin's declaration (:meth:`ShapePlugin.dfile_layout`).

    A particle is ``shape_columns`` numbers, the centre (``dim`` numbers),
    then ``orientation_columns`` numbers; ``fields`` names all of them in
    file order (for messages). ``splice_angle``: line 4 holds β.
    ``legacy``: OVAL's own shape, whose line 1 is its ``kshape`` number;
    any other shape's line 1 is ``shape.<name>`` (oval's extension).
    """

    shape: str
    kshape: int
    dim: int
    shape_columns: int
    orientation_columns: int
    fields: tuple[str, ...]
    splice_angle: bool
    legacy: bool

    @property
    def columns(self) -> int:
        """Numbers per particle."""
        return len(self.fields)


class ShapePlugin:
    """Base for shape plugins.

    Subclasses set ``name`` (the registered name, which files record),
    ``kshape`` (OVAL's D-file code 1–5 for its own shapes; leave 0 for any
    other), ``dim``, ``kernel_module`` (import path of the module holding
    ``pair_contact``), ``rotation`` (``"planar"`` or ``"isotropic"``: which
    rotation integrator the core composes; see
    :data:`oval_core.compose.ROTATIONS`), the D-file layout
    (``dfile_columns``, ``orientation_columns``, optionally ``dfile_fields``
    and ``has_splice_angle``) and implement :meth:`build` and
    :meth:`dfile_rows`.
    """

    kind = "shape"
    name = ""
    #: OVAL's code for its five shapes (D-file line 1); 0 for another shape,
    #: whose D-files carry ``shape.<name>`` on line 1 instead
    kshape = 0
    dim = 2
    kernel_module = ""
    rotation = "planar"
    #: per-contact geometry history columns the shape keeps (0: none); with
    #: G > 0 the kernel module provides ``pair_contact_history`` and the
    #: kernel calls it instead of ``pair_contact`` (see the module docstring)
    geometry_history = 0
    #: contact points per pair, K (1: ``pair_contact``); K > 1: the kernel
    #: module provides ``pair_contact_point`` and each point is a contact of
    #: its own (see the module docstring)
    contact_points = 1
    #: number of columns of a particle line in the D-file: the shape's own
    #: numbers, the centre (dim numbers), the orientation numbers
    dfile_columns = 0
    #: number of orientation columns among them (after the positions)
    orientation_columns = 0
    #: the names of those columns in file order, for the D-file reader's
    #: messages (default: ``size``/``shape2``…, ``x1``…, ``orientation1``…)
    dfile_fields: tuple[str, ...] = ()

    def dfile_layout(self) -> DFileLayout:
        """The D-file layout this plugin declares, checked.

        Raises PluginError naming the plugin when the declaration cannot
        describe a particle line (no shape column, a field list of another
        length, a dimension other than 2 or 3)."""
        key = f"shape.{self.name}"
        dim = int(self.dim)
        columns = int(self.dfile_columns)
        orientation = int(self.orientation_columns)
        shape_columns = columns - dim - orientation
        if dim not in (2, 3):
            raise PluginError(f"{key}: dim must be 2 or 3, got {self.dim!r}")
        if orientation < 0 or shape_columns < 1:
            raise PluginError(
                f"{key}: dfile_columns = {self.dfile_columns!r} leaves no shape column before "
                f"the centre ({dim} numbers) and the {orientation} orientation column(s); "
                "declare dfile_columns = shape numbers + dim + orientation_columns"
            )
        fields = tuple(str(f) for f in self.dfile_fields)
        if not fields:
            fields = (("size",) + tuple(f"shape{k}" for k in range(2, shape_columns + 1))
                      + tuple(f"x{k}" for k in range(1, dim + 1))
                      + tuple(f"orientation{k}" for k in range(1, orientation + 1)))  # fmt: skip
        if len(fields) != columns:
            raise PluginError(f"{key}: dfile_fields names {len(fields)} columns, "
                              f"dfile_columns = {columns}")  # fmt: skip
        from oval_core.scene import KSHAPE_PLUGINS

        return DFileLayout(
            shape=self.name, kshape=int(self.kshape or 0), dim=dim, shape_columns=shape_columns,
            orientation_columns=orientation, fields=fields,
            splice_angle=bool(self.has_splice_angle),
            legacy=KSHAPE_PLUGINS.get(int(self.kshape or 0)) == self.name,
        )  # fmt: skip

    def build(self, assembly) -> ShapeData:  # pragma: no cover - interface
        raise NotImplementedError

    def dfile_rows(self, data: ShapeData, positions: np.ndarray, orient: np.ndarray) -> np.ndarray:
        """Rows of a D-file particle section (n, dfile_columns) for the current state."""
        raise NotImplementedError  # pragma: no cover - interface

    def validate(self, assembly) -> None:
        """Raise InputError naming the particle line when the data are out of range."""

    @staticmethod
    def require_positive(assembly, column: int, field: str) -> None:
        """Refuse a D-file whose shape column ``column`` is not positive for
        some particle, naming the file, the particle's line and ``field``."""
        values = assembly.shape_params[:, column]
        bad = np.flatnonzero(~(values > 0))
        if bad.size:
            k = int(bad[0])
            line = int(assembly.lines[k]) if assembly.lines is not None else None
            raise InputError(f"particle {k + 1}: {field} must be positive, got {values[k]!r}",
                             file=assembly.source, line=line, field=field)  # fmt: skip

    def fb_columns(self, data: ShapeData) -> np.ndarray:
        """(n, 2) half-width and height/width ratio, as Fb-files list them (§10.6.2)."""
        radius = data.params[:, 0]
        return np.column_stack([radius, np.ones_like(radius)])

    # --- shape facts the applications ask for (defaults for a round shape) ---
    #: whether the shape has an aspect ratio (``oval pack --aspect``);
    #: None when the plugin does not say
    elongated: bool | None = None
    #: whether the D-file's line 4 holds a splice angle β (ovals, ovoids)
    has_splice_angle = False
    #: the period of the orientation angle θ (π for a body symmetric under a
    #: half turn), or None when θ is not reduced
    orientation_period: float | None = None
    #: D-file column checks: column index → (what is expected, test), read
    #: by the D-file reader beyond :meth:`validate` (ellipses: ratio ≤ 1)
    dfile_column_checks: Mapping = MappingProxyType({})

    def check_pack_aspect(self, low: float, high: float, beta: float | None) -> None:
        """Refuse aspect ratios ``oval pack`` cannot make of this shape (the
        oval's eq. (2) bounds); raise InputError naming ``--aspect``."""

    def outline(self, columns, beta: float, scale: float) -> tuple:
        """The body-frame outline for plots, × ``scale``: ``("circle", r)``,
        ``("ellipse", rx, ry)``, ``("arcs", points, radii)`` (arc k from point
        k to point k + 1, counter-clockwise) or ``("polygon", points)`` (the
        corners, counter-clockwise — flat sides, or any curve sampled); ``columns``
        are the Fb columns (half-width, ratio). A shape that gives none is
        drawn as its mean-radius circle."""
        return ("circle", float(columns[0]) * scale)

    # ``pack_columns(rng, mean_radius, aspect) -> (shape_params, orientations)``:
    # a shape that defines it can be packed by ``oval pack`` (docs/plugin-guide.md)


class ContactPlugin:
    """Base for contact-model plugins.

    Subclasses set ``name``, ``imodel`` (RunFile, §8.1.11), ``kernel_module``
    (holding ``contact_force`` and ``reset_history``), ``history_size`` and
    implement :meth:`parameters` and :meth:`critical_time_step`.
    """

    kind = "contact"
    name = ""
    imodel = 0
    kernel_module = ""
    #: columns of the history block the model uses (the core adds one after them)
    history_size = 3
    #: the history column holding Thornton & Randall's T* (Fc-files), if any
    tstar_column: int | None = None
    #: keep the model's history columns while the pair is apart but within
    #: the reach (the core then resets them only when the pair leaves it)
    persistent_history = False
    #: the history column the model sets > 0 while the pair is bonded: a
    #: bonded pair apart (but within the reach) counts as a contact
    bond_column: int | None = None

    def reach(self, mparams) -> float:
        """How far beyond touching the model acts: a surface gap (length).
        0 (the default): the model is called only while the surfaces overlap,
        and the kernel compiles no reach at all. A positive reach makes the
        core call ``contact_force`` for every candidate pair whose gap is
        within it, with the gap as a negative overlap."""
        return 0.0

    def parameters(self, run_params, extra: dict) -> np.ndarray:  # pragma: no cover
        """The float array ``mparams`` handed to ``contact_force``."""
        raise NotImplementedError

    def critical_time_step(self, mass_min: float, radius_min: float, mparams) -> float:
        """The largest time step this model advises (OVAL's "maximum advised")."""
        raise NotImplementedError  # pragma: no cover

    def stiffness(self, mparams, overlap: float = 0.0, rcurv: float = 1.0) -> float:
        """Normal stiffness against the overlap at this state, for damping and the servo."""
        raise NotImplementedError  # pragma: no cover

    def mass_for_time_step(self, dt: float, radius_min: float, mparams) -> float:
        """The smallest particle's mass that makes ``dt`` 0.8 of the advised step."""
        raise NotImplementedError  # pragma: no cover


def contact_reach(plugin, mparams) -> float:
    """The reach a contact plugin declares for these parameters, checked: a
    finite gap >= 0, and a ``bond_column`` among the model's history
    columns. Raises PluginError naming the plugin."""
    key = f"contact.{getattr(plugin, 'name', '?')}"
    reach_of = getattr(plugin, "reach", None)
    reach = float(reach_of(mparams)) if callable(reach_of) else 0.0
    if not (reach >= 0.0 and np.isfinite(reach)):
        raise PluginError(f"{key}: reach(mparams) must be a finite gap >= 0, got {reach!r}")
    bond = getattr(plugin, "bond_column", None)
    if bond is not None and not 0 <= int(bond) < int(plugin.history_size):
        raise PluginError(f"{key}: bond_column = {bond!r} is not one of its "
                          f"history_size = {plugin.history_size} history columns")  # fmt: skip
    return reach


def declared_value_fits(declared: tuple, value) -> bool:
    """Whether ``value`` fits a plugin's ``declared_parameters`` entry:
    ``(check, allowed)`` takes a finite number (not a bool) that ``check``
    accepts; ``(check, allowed, kinds)`` a value of the Python type(s)
    ``kinds`` (e.g. ``str``, ``list``, ``bool``) that ``check`` accepts."""
    check, _allowed, *kinds = declared
    if kinds:
        accepted = kinds[0] if isinstance(kinds[0], tuple) else (kinds[0],)
        if isinstance(value, bool) and bool not in accepted:
            return False
        fits = isinstance(value, accepted)
    else:
        fits = (isinstance(value, int | float) and not isinstance(value, bool)
                and math.isfinite(value))  # fmt: skip
    return bool(fits and check(value))


class BoundaryPlugin:
    """Base for boundary plugins (manual §7).

    Subclasses set ``name`` and ``kernel_module`` (holding
    ``branch_vector`` and ``boundary_interactions``) and may implement
    :meth:`check` (refuse a scene the boundary cannot serve, naming the
    field) and :meth:`parameters` (the float array ``bparams``).
    """

    kind = "boundary"
    name = ""
    kernel_module = ""
    #: whether the boundary has rigid walls (its kernel module then holds
    #: ``wall_planes`` and the core composes the wall stage)
    walls = False
    #: whether ``boundary_interactions`` reads or changes the particles'
    #: forces or torques; a threaded kernel then sums the threads' forces
    #: before it, else inside the integration (one parallel loop fewer)
    touches_forces = True

    def check(self, run) -> None:
        """Raise InputError or PluginError when the scene asks for what this
        boundary cannot do."""

    def periodic_axes(self, run) -> np.ndarray:
        """(3,) int64: 1 for each direction with periodic images, 0 for one
        closed by walls (the neighbour search then seeks no images there)."""
        return np.ones(3, dtype=np.int64)

    def wall_count(self, run) -> int:
        """How many rigid walls the boundary has (rows of ``wall_planes``)."""
        return 0

    def output_columns(self, run) -> dict:
        """Scalars each output record carries for this boundary (its
        ``record["extra"]``: the A-file's extra columns, the archive): rigid
        walls' positions and stresses; none for periodic sides."""
        return {}

    def place_walls(self, run) -> None:
        """Called once the state is built and before the first neighbour
        search, when the boundary has walls: it may move the particles into
        the cell and widen the reference cell ``run.H0`` to the walls."""

    def parameters(self, run) -> np.ndarray:
        """The float array ``bparams`` handed to ``boundary_interactions``."""
        return np.zeros(1)

    def batch_limit(self, run) -> int | None:
        """The most deformation steps the next kernel batch may take before
        the boundary must be updated in Python (:meth:`after_batch`), or None
        when it sets no limit (tight-fitting strings found again every
        ``ncownt`` steps, §8.1.4)."""
        return None

    def after_batch(self, run, steps: int) -> None:
        """Called after each kernel batch with the deformation steps it took."""

    def boundary_work(self, run) -> float:
        """Work the boundary's own forces did since the start of the run that
        V σ:L does not count (a membrane's forces on the motion relative to
        the mean field); work1t includes it. 0 for sides whose work is V σ:L."""
        return 0.0

    def restart_arrays(self, run) -> dict:
        """The boundary's own state a C-file keeps beside the core's (name →
        numpy array; stored as ``boundary_<name>``), so a restart continues
        bit for bit: none for periodic sides (rigid walls' state is the
        core's)."""
        return {}

    def restore_arrays(self, run, arrays: dict) -> None:
        """Put back what :meth:`restart_arrays` saved (``arrays``, empty for
        a C-file that holds none), once the restarted run's state is built
        and the core's arrays are back; refuse (InputError) a file that
        cannot continue this run. The saved arrays are also readable before
        the state is built, as ``run.scene.restart["boundary_arrays"]``."""


class ControlPlugin:
    """Base for control plugins (manual §8.2.1–2).

    Subclasses set ``name``, ``kernel_module`` (holding ``cell_rate``) and
    ``needs_stiffness`` (whether the kernel must estimate the assembly's
    stiffness while a stress component is held), and may implement
    :meth:`check`, :meth:`check_stress_control` and :meth:`parameters`.
    """

    kind = "control"
    name = ""
    kernel_module = ""
    needs_stiffness = False

    def check(self, run) -> None:
        """Refuse a scene whose path this control cannot follow."""

    def check_stress_control(self, run, segment) -> None:
        """Called at the start of a segment that holds a stress component."""

    def parameters(self, run) -> np.ndarray:
        """The float array ``cparams`` handed to ``cell_rate``."""
        return np.zeros(1)


class BodyForcePlugin:
    """Base for body-force plugins (gravity; manual "Things to do").

    Subclasses set ``name`` and ``kernel_module`` (holding ``body_forces``)
    and implement :meth:`parameters`. A scene that selects none compiles the
    core's empty stage.
    """

    kind = "body"
    name = ""
    kernel_module = ""

    def check(self, run) -> None:
        """Refuse a scene this body force cannot act in."""

    def parameters(self, run) -> np.ndarray:  # pragma: no cover - interface
        """The float array ``fparams`` handed to ``body_forces``."""
        raise NotImplementedError
