"""thesislib: a reproducible re-implementation of a 2016 master thesis on terrain classification
for the hexapod AMOS II from proprioceptive and tactile sensing, and on neural-network pruning.

Modules (import them directly; this package initialiser stays thin):

- :mod:`thesislib.config`      the two scales (``SCALE=quick`` / ``SCALE=full``) and paths
- :mod:`thesislib.terrains`    Tables 4.3/4.4, terrain noise (Eq 4.3-4.5), similarity (Eq 5.2)
- :mod:`thesislib.cpg`         the 2-neuron CPG and tripod gait (Table 4.2, Eq 4.1-4.2)
- :mod:`thesislib.simulation`  MuJoCo AMOS II runs and the stored sensor sweep (chapter 4)
- :mod:`thesislib.features`    feature vectors (section 4.5, Eq 4.6-4.11)
- :mod:`thesislib.datasets`    the datasets of Table 4.5 (section 4.6)
- :mod:`thesislib.network`     kitt_nn, the feedforward network with removable synapses (ch. 3)
- :mod:`thesislib.data`        XOR and MNIST (section 3.4.3)
- :mod:`thesislib.pruning`     the pruning algorithm and minimal-structure analysis (3.4, 5.2)
- :mod:`thesislib.recording`   rerun recordings of gait sessions, training and pruning
- :mod:`thesislib.runner`      headless notebook execution with nbclient
- :mod:`thesislib.plotting`    the shared plot style and atomic figure/table writers
"""

__version__ = "0.1.0"
