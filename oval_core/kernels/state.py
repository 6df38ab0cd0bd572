"""The state the time-step kernel works on, as named tuples of arrays.

numba passes a named tuple of arrays into compiled code by value (the array
views, not copies) and reads its fields by name at no cost, so the step
kernel takes one :class:`KernelState` instead of forty arrays, and the only
place that lists them is :meth:`oval_core.run.Run.kernel_state`. Arrays are
float64 unless noted; n particles, m candidate contacts.
"""

from collections import namedtuple

#: per particle: ``pos`` (n, 3) centres (never wrapped into the cell),
#: ``vel`` (n, 3) fluctuating velocities (the mean field L·x excluded),
#: ``omega`` (n, 3) angular velocities, ``orient`` (n, 4) orientation (2D:
#: θ, cos θ, sin θ; 3D: unit quaternion w, x, y, z), ``force``/``torque``
#: (n, 3), ``mass`` (n,), ``inertia`` (n, 3) principal moments, ``coef``
#: (n, 6) damping coefficients (see ``rotation.damping_coefficients``),
#: ``radius`` (n,) mean radius, ``params`` (n, P) the shape's parameters,
#: ``body`` (n, 3) the body force on each particle (written by a body-force
#: plugin; untouched when the scene selects none)
Particles = namedtuple(
    "Particles", "pos vel omega orient force torque mass inertia coef radius params body"
)

#: per candidate pair, in CSR order: ``start`` (n + 1,) int64 first entry of
#: each i, ``nb_j`` (m,) int64 partner, ``nb_k`` (m, 3) int64 image shift,
#: ``hist`` (m, H) the contact model's history (its last column: energy
#: dissipated by sliding since the contact formed), ``cfn`` (m,) normal force,
#: ``cft`` (m, 3) tangential force on j, ``cnorm`` (m, 3) unit normal,
#: ``carm`` (m, 3) arm of i, ``cflag`` (m,) int8: 0 open, 1 sticking, 2 sliding
Contacts = namedtuple("Contacts", "start nb_j nb_k hist cfn cft cnorm carm cflag")

#: the cell: ``H0`` reference matrix (columns are the cell's edges), ``F``
#: deformation gradient, ``Fdot`` its rate, ``F_build`` F at the last
#: neighbour build, ``stress`` σ (compression negative), ``stiff`` the
#: affine stiffness per component (for the servo); all (3, 3)
Cell = namedtuple("Cell", "H0 F Fdot F_build stress stiff")

#: the control of the present segment: ``mask`` (6,) int64, 1 where the
#: component (11, 22, 33, 12, 13, 23) is stress-controlled; ``rate`` (6,)
#: defrat; ``target`` (12,) the stress targets and 6 words of controller
#: state; ``cparams`` the control plugin's parameters
Control = namedtuple("Control", "mask rate target cparams")

#: rigid walls (manual §7.3), w walls: ``plane`` (w, 6) a point of each wall
#: and its unit normal into the assembly (set every step by the boundary's
#: ``wall_planes`` from the present cell), ``hist`` (n·w, H) the contact
#: model's history of particle i against wall k in row i·w + k (its last
#: column: energy dissipated by sliding), ``flag`` (n·w,) int8 0 open, 1
#: sticking, 2 sliding, ``force`` (w, 3) the force each wall exerts on the
#: particles (last step), ``wparams`` the contact model's parameters with
#: the wall friction ``frictw``, ``work_stress`` (3, 3) the average stress
#: from the moments of every contact force (whose power is the boundary work;
#: the cell's ``stress`` holds the walls' own normal stresses in the walled
#: directions); w = 0 (empty arrays) without walls
Walls = namedtuple("Walls", "plane hist flag force wparams work_stress")

#: everything one call of the kernel needs; ``mparams``, ``bparams`` and
#: ``fparams`` are the contact, boundary and body-force plugins' parameters;
#: ``fpar``, ``ipar`` (int64) and ``acc`` are indexed by :mod:`.slots`
KernelState = namedtuple(
    "KernelState",
    "particles contacts cell control mparams bparams fparams fpar ipar acc walls",
)
