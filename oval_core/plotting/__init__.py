"""OVALPLOT's framework: options, plot types, data and the SVG canvas (manual §15–21).

* :mod:`.framework` — :class:`~.framework.PlotType`, the plot context, the
  option table and ``oval plot``; the 14 built-in types are plugins
  (``oval_plugins.plot_types``) found through the entry points.
* :mod:`.data` — the states a plot reads (G-files) and the movement and
  stress filters.
* :mod:`.svg` — the page: :class:`~.svg.Canvas`, layout, colours, numbers.

The framework imports the core through :mod:`oval_core.api` where it can;
it never imports ``oval_core.apps``, ``oval_core.cli`` or a plugin module
directly (plot types are found through the registry). Plot plugins reach
these names through :mod:`oval_core.api`.
"""
