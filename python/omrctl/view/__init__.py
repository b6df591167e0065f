"""The view layer: figures and clips of a recorded run: :mod:`.plots` (the paper's
figures), :mod:`.animate` (a GIF/MP4 top view), :mod:`.render` (MuJoCo's own clip),
:mod:`.log_plot` (the figures of a robot log) and :mod:`._plotting` (matplotlib on
demand).  The studies draw through it; it imports only the layers below (core, world,
loop)."""
