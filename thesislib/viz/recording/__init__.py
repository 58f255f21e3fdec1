"""Rerun recordings (``.rrd``): gait sessions per terrain, and a network's training and pruning.

The thesis had a GUI that drew the network and its training live (section 3.3). Here the same
views are rerun recordings, replayed with ``rerun path.rrd``:

- :mod:`~thesislib.viz.recording.rrd` streams, atomic files, :func:`read_rrd`, :func:`logged`,
  :func:`read_blueprint`, and the blueprint helpers every recording shares (``blueprint``,
  ``follow_view_3d``, ``series_view``, ``fixed_view_2d``: same panels, a camera that follows
  the robot, plots named with units whose legends keep off the curves);
- :mod:`~thesislib.viz.recording.training_views` :func:`record_training`,
  :mod:`~thesislib.viz.recording.pruning_views` :func:`record_pruning` (both draw the network
  with :mod:`~thesislib.viz.recording.network_views`), :mod:`~thesislib.viz.recording.xor_views`
  :func:`record_xor_views` (both for XOR);
- :mod:`~thesislib.viz.recording.gait` :func:`record_gait`;
- :mod:`~thesislib.viz.recording.crossing` :func:`record_crossing` (a walk across terrain
  patches with the online classifier's prediction and confidence beside the true terrain);
- ``python -m thesislib.viz.recording`` (``make recordings``) writes them all.

The network drawing is :func:`thesislib.viz.network.network_lines` (re-exported here, with
:func:`~thesislib.viz.network.network_layout`).
"""

from pathlib import Path

from ...config import recordings_dir
from ..network import network_layout, network_lines
from .crossing import record_crossing
from .gait import record_gait
from .pruning_views import record_pruning
from .rrd import logged, read_blueprint, read_rrd
from .training_views import record_training
from .xor_views import record_xor_views

__all__ = [
    "RECORDINGS_DIR",
    "read_rrd",
    "read_blueprint",
    "logged",
    "network_layout",
    "network_lines",
    "record_training",
    "record_pruning",
    "record_xor_views",
    "record_gait",
    "record_crossing",
]


def __getattr__(name: str) -> Path:
    # RECORDINGS_DIR: $THESIS_RECORDINGS_DIR or recordings/, read when accessed
    if name == "RECORDINGS_DIR":
        return recordings_dir()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
