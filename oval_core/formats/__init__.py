"""The files a scene is read from and a run writes for a later run.

* :mod:`.runfile` — OVAL's RunFile (manual §8), read and written.
* :mod:`.dfile` — the D-file StartFile (§9), read and written.
* :mod:`.legacy` — the RunFile + StartFile pair as one
  :class:`~oval_core.scene.Scene` (:func:`~.legacy.scene_from_legacy`).
* :mod:`.toml_scene` — the TOML scene, oval's own front end.
* :mod:`.restart` — the restart C-files and E-files (HDF5).

Readers and writers only: they import the scene, the errors and each other,
never ``oval_core.apps``, ``oval_core.cli``, the plotting or any plugin.
Plugins reach these functions through :mod:`oval_core.api`.
"""
