"""thesislib: a reproducible re-implementation of a 2016 master thesis on terrain classification
for the hexapod AMOS II from proprioceptive and tactile sensing, and on neural-network pruning.

Modules (import them directly; this package initialiser stays thin):

- :mod:`thesislib.config`     the two scales (``SCALE=quick`` / ``SCALE=full``) and paths
- :mod:`thesislib.terrains`   Tables 4.3/4.4, terrain noise (Eq 4.3-4.5), similarity (Eq 5.2)
- :mod:`thesislib.runner`     headless notebook execution with nbclient
"""

__version__ = "0.1.0"
