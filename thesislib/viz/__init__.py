"""Figures and recordings: everything the project draws.

- :mod:`thesislib.viz.style`     the shared plot style and atomic figure/table writers
- :mod:`thesislib.viz.network`   one network drawing (layout, synapse lines and colours) for
  matplotlib (:func:`~thesislib.viz.network.draw_network`) and rerun
  (:func:`~thesislib.viz.network.network_lines`)
- :mod:`thesislib.viz.recording` rerun recordings of gait sessions, training and pruning
  (``python -m thesislib.viz.recording``)

Import the modules directly; this initialiser imports nothing (no matplotlib, no rerun).
"""
