"""Periodic boundaries on every side (manual §7.1): the default.

The cell is the parallelogram (parallelepiped) of the D-file's ``xcell``
deformed by F; particles leave through one side and come back through the
other as images, positions are never wrapped. This plugin checks that a
scene asks for nothing else: other boundary types are separate plugins
chosen by ``iflexc`` (per segment) and ``nplatn``.
"""

from oval_core.api import BoundaryPlugin, InputError, PluginError

IFLEXC_PLUGINS = {1: "tight_fitting", 2: "tight_fitting", 3: "tight_fitting",
                  4: "tight_fitting", 5: "tight_fitting", 9: "rigid_flat"}  # fmt: skip


class Periodic(BoundaryPlugin):
    name = "periodic"
    kernel_module = "oval_plugins.boundary_periodic.kernels"
    touches_forces = False  # boundary_interactions does nothing

    def check(self, run) -> None:
        scene = run.scene
        if scene.params.nplatn:
            raise InputError(
                f"nplatn = {scene.params.nplatn} asks for external-particle boundaries "
                "(manual §7.4), which need the 'boundary.external_particles' plugin; with "
                "periodic boundaries set nplatn = 0",
                file=scene.runfile or None,
                field="nplatn",
            )
        for segment in scene.segments:
            if segment.iflexc:
                digits = f"{segment.iflexc:02d}"
                wanted = {IFLEXC_PLUGINS.get(int(d)) for d in digits if d != "0"}
                raise PluginError(
                    f"{scene.runfile or 'scene'}: line {segment.line}: field 'iflexc': "
                    f"iflexc = {segment.iflexc} needs boundary plugin(s) "
                    f"{', '.join('boundary.' + w for w in sorted(filter(None, wanted)))}, "
                    "which this scene does not select (only periodic boundaries are loaded)"
                )


plugin = Periodic()
