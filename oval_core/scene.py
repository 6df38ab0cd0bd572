"""The scene: one in-memory description of a run, whatever front end made it.

A scene comes either from the legacy RunFile + StartFile pair (manual §8–9,
see :mod:`oval_core.formats.legacy`) or from a TOML scene file (see
:mod:`oval_core.formats.toml_scene`). Both produce the same :class:`Scene`, which the
time loop runs. Field names follow the manual where a user will search for
them (``icontr``, ``defrat``, ``igoal`` …).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: kshape (D-file line 1, manual §9.1.1) → the shape plugin that reads it.
KSHAPE_PLUGINS = {1: "circle", 2: "oval", 3: "ellipse", 4: "sphere", 5: "ovoid"}
#: the other way: the legacy shapes' names → their kshape. Any other shape is
#: recorded in files by its registered name (docs/formats.md, "D-file").
LEGACY_KSHAPES = {name: kshape for kshape, name in KSHAPE_PLUGINS.items()}
#: imodel (RunFile, manual §8.1.11) → contact plugin. OVAL's text calls the
#: linear model both 0 and 1; both are accepted.
IMODEL_PLUGINS = {0: "linear", 1: "linear", 5: "hertz_mindlin"}


@dataclass
class RunParameters:
    """The general-information section of a RunFile (manual §8.1).

    Attributes keep the manual's names. ``kn`` is OVAL's normal stiffness,
    force per *indentation* (half the overlap); with Hertz–Mindlin it holds
    the shear modulus G and ``kratio`` holds Poisson's ratio.
    """

    title: str = ""
    algori: int = 1
    ivers: int = 1
    ncownt: int = 0
    iout2: int = 0
    iout3: int = 0
    istart: int = 1
    iend: int = 0
    idef: int = 0
    iupdtm: int = 200
    icirct: int = 0
    imodel: int = 0
    nplatn: int = 0
    nloop1: int = 3
    kn: float = 1.0
    kratio: float = 1.0
    frict: float = 0.5
    frictw: float = 0.5
    rho: float = 0.0
    sep: float = 0.4
    pcrit: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xseed: float = 0.64
    rmsvel: float = 0.0
    rfree: tuple[float, float, float] = (0.0, 0.0, 0.0)
    dt: float = 0.0
    #: the 5 extra integer lines of ivers=3/4 and the 8 extra real lines of ivers=4
    extra_ints: tuple[int, ...] = ()
    extra_reals: tuple[float, ...] = ()


@dataclass
class Segment:
    """One line of the deformation-stress path (manual §8.2).

    ``icontr`` keeps its six digits as a string (order 11, 22, 33, 12, 13, 23;
    0 = deformation rate, 1 = stress rate). ``defrat`` holds the six rates in
    the same order. ``line`` is the line in the source file, for messages.
    """

    icontr: str = "000000"
    defrat: tuple[float, float, float, float, float, float] = (0.0,) * 6
    igoal: int = 70
    krotat: int = 0
    finalv: float = 0.0
    ipts: int = 1
    idump: int = 0
    iflexc: int = 0
    imicro: int = 0
    ibodyf: int = 0
    defdot: float = 0.0
    ipts2: int = 0
    iplot: int = 0
    line: int | None = None

    @property
    def stress_controlled(self) -> tuple[bool, ...]:
        """Per component (11, 22, 33, 12, 13, 23): True where the stress rate is given."""
        return tuple(c == "1" for c in self.icontr)


#: Voigt-like order of the six components of icontr/defrat: (row, column).
COMPONENTS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


@dataclass
class Assembly:
    """The particles and the cell of a StartFile (manual §9).

    Attributes
    ----------
    kshape : int
        1 circle, 2 oval, 3 ellipse, 4 sphere, 5 ovoid (§9.1.1); for another
        shape, the ``kshape`` its plugin declares (0: none).
    dim : int
        2 or 3.
    xcell : (3, 3) float array
        Reference cell matrix, upper triangular: diagonal = the spacings of the
        periodic boundaries, ``xcell[0, 1]``, ``xcell[0, 2]``, ``xcell[1, 2]`` =
        the shear offsets of D-file line 3. Columns are the cell's edge
        vectors. In 2D ``xcell[2, 2]`` is kept but unused (the cell is given
        unit thickness).
    beta : float or None
        Splice angle in degrees (ovals, ovoids only).
    shape_params : (n, P) float array
        The shape columns of each particle line, as written (e.g. radius;
        half-width and ratio for ovals).
    positions : (n, 3) float array
        Particle centres; z = 0 in 2D.
    orientations : (n, k) float array
        The orientation columns as written in the file (degrees for ovals and
        ellipses; γ1, γ2 for ovoids), k = 0 for circles and spheres.
    source : str
        Where it came from (file name), for messages and output headers.
    shape : str
        The registered name of the shape plugin (``"circle"``, or a third
        party's ``"capsule"``), which files record; left empty, the name of
        the legacy ``kshape`` (1–5), or ``""`` when ``kshape`` is none of them.
    """

    kshape: int
    dim: int
    xcell: np.ndarray
    shape_params: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray
    beta: float | None = None
    source: str = ""
    #: particle line numbers in the source file (0: not known), for error messages
    lines: np.ndarray | None = None
    shape: str = ""
    #: particles appended from other files (a boundary's platens, §7.4): pairs
    #: (first particle index, file), each part running to the next or the end;
    #: their ``lines`` are lines of that file
    parts: tuple = ()

    def __post_init__(self) -> None:
        legacy_name = KSHAPE_PLUGINS.get(self.kshape, "")
        # an OVAL shape's name goes with its kshape (also after replace(kshape=...))
        if not self.shape or (legacy_name and self.shape in LEGACY_KSHAPES):
            self.shape = legacy_name or self.shape

    @property
    def n(self) -> int:
        return int(self.positions.shape[0])

    def where(self, i: int) -> tuple[str | None, int | None]:
        """The file and line of particle ``i`` (0-based), for messages."""
        source = self.source
        for first, name in self.parts:
            if i >= first:
                source = name
        line = int(self.lines[i]) if self.lines is not None else 0
        return source or None, line or None  # line 0: not known

    @property
    def legacy(self) -> bool:
        """True when the shape is one of OVAL's (kshape 1–5 under its own
        name): its files carry the number, in OVAL's exact layout."""
        return KSHAPE_PLUGINS.get(self.kshape) == self.shape


@dataclass
class Scene:
    """Everything a run needs.

    ``plugins`` maps a plugin kind to the chosen name, e.g.
    ``{"shape": "circle", "contact": "linear", "boundary": "periodic",
    "control": "servo", "writers": ["afile", "bfile", "screen"]}``;
    ``plugin_params`` carries extra parameters per ``kind.name`` from a TOML
    scene. ``name`` is the core name used for output files (the RunFile's
    name, ``A<name>.txt``, ``B<name>`` …).
    """

    name: str
    params: RunParameters
    segments: list[Segment]
    assembly: Assembly
    plugins: dict = field(default_factory=dict)
    plugin_params: dict = field(default_factory=dict)
    runfile: str = ""
    startfile: str = ""
    #: restart state (from a C-file, istart=3); None for D-/E-file starts
    restart: dict | None = None


#: iflexc digit → the boundary plugin that makes it (manual §8.2.8)
IFLEXC_BOUNDARIES = {1: "tight_fitting", 2: "tight_fitting", 3: "tight_fitting",
                     4: "tight_fitting", 5: "tight_fitting", 9: "rigid_flat"}  # fmt: skip


def implied_boundary(scene: Scene) -> str:
    """The boundary plugin OVAL's own inputs choose: external particles when
    ``nplatn`` > 0, the plugin of the ``iflexc`` digits of the path
    otherwise (periodic when every segment has 0).

    Raises InputError for a digit the dimension cannot have (tight-fitting
    boundaries, 1–5, are 2D only), naming the file, the segment's line and
    ``iflexc``.
    """
    from oval_core.errors import InputError

    if scene.params.nplatn:
        return "external_particles"
    wanted = set()
    for segment in scene.segments:
        digits = {d for d in divmod(segment.iflexc, 10) if d}
        if scene.assembly.dim == 3 and digits - {9}:
            raise InputError(
                f"iflexc = {segment.iflexc}: tight-fitting boundaries (digits 1-5) are 2D only "
                "(manual §8.2.8); a 3D assembly takes 0, 9, 90 or 99",
                file=scene.runfile or None, line=segment.line, field="iflexc",
            )  # fmt: skip
        wanted |= {IFLEXC_BOUNDARIES[d] for d in digits if d in IFLEXC_BOUNDARIES}
    if "rigid_flat" in wanted:  # walls with anything else: rigid_flat says what it cannot do
        return "rigid_flat"
    if len(wanted) == 1:
        return wanted.pop()
    return "periodic"
