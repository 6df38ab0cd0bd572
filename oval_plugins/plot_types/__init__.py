"""plot.*: the built-in plot types of OVALPLOT (manual §20, Table 7) and types 19–21.

One module per type; each module's ``plugin`` is a
:class:`oval_core.api.PlotType` declared as the entry point
``plot.<stem>``. ``oval plot --type <stem>`` imports only the one it draws.
"""
