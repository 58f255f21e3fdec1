"""The terrain mapping: raw terrain features (Table 4.3) onto MuJoCo floor parameters.

Each run's five noised features set the floor geom, which has ``priority=1`` so its values are
used exactly in every contact, and the heightfield's amplitude (:func:`terrain_physics`):

=============  ==================================  =====================================================
feature        MuJoCo parameter                    reasoning
=============  ==================================  =====================================================
roughness r    friction mu = (0.1 + 0.11 r) /      lpzrobots multiplies roughnesses into Coulomb mu;
(0..10)        (1 + s / 10)                        mu 0.1 (smooth) .. 1.2 (rough, concrete).
slipperiness   divides mu (above)                  MuJoCo has no ODE force-dependent slip: a slippy
s (0..100)                                         terrain is one with low friction (ice: mu 0.009).
hardness h     solref time constant                stiffness ~ 1/tau^2: hard 0.02 s (= 2 dt, MuJoCo's
(0..100)       tau = 0.02 + 0.015 (1 - h/100)      floor) .. soft 0.035 s (softer: foam runs sank/flipped).
elasticity e   solref damping ratio                elastic = under-damped contact; tau is divided by
(0..2)         zeta = 1 - 0.1 e; tau -> tau/zeta   zeta so that damping changes, not stiffness
                                                   (zeta < 0.8 made soft bumpy foam flip or sink).
height H       heightfield peak-to-peak            bumps at footstep scale (5 cm cells, ~5 cm
(0..0.1)       amplitude 1.0 H (rock: 10 cm)       correlation); 2.7-5x more run-to-run spread on rock.
=============  ==================================  =====================================================

Values outside the table's ranges (terrain noise has no upper clip, Eq 4.5) are clipped to the
physically valid range of each parameter (h to [0, 100], e to [0, 2], amplitude to
:data:`MAX_AMPLITUDE` = 0.16 m, the heightfield's compiled elevation). At the thesis's noise
levels this happens routinely (e.g. about half of concrete's hardness draws at ``std_p`` 0.2),
so it is counted, not warned about: :func:`clipped_counts` (and
:attr:`thesislib.sim.SimResult.clipped`) say how many runs had each feature clipped;
:func:`thesislib.sim.simulate` warns (:class:`ClippedFeatureWarning`) when it clips runs of a
noise level above the thesis's largest (0.2) or of explicitly given features.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "terrain_physics",
    "clipped_counts",
    "ClippedFeatureWarning",
    "TAU_HARD",
    "TAU_SOFT",
    "ZETA_ELASTIC",
    "HEIGHT_GAIN",
    "MAX_AMPLITUDE",
]

HEIGHT_GAIN = 1.0  # heightfield peak-to-peak amplitude (m) per unit of the height feature
MAX_AMPLITUDE = 0.16  # m, the heightfield's compiled elevation (upper clip; must match scene.xml)
TAU_HARD = 0.02  # s, solref time constant of the hardest terrain (= 2 dt, MuJoCo's floor)
TAU_SOFT = 0.035  # s, of the softest terrain (0.05: foam runs flipped or sank)
ZETA_ELASTIC = 0.8  # solref damping ratio of the most elastic terrain (1: rigid)


class ClippedFeatureWarning(UserWarning):
    """Terrain features outside their physically valid range were clipped (see the message)."""


def _as_features(features) -> np.ndarray:
    f = np.atleast_2d(np.asarray(features, dtype=float))
    if f.shape[1] != 5 or not np.isfinite(f).all():
        raise ValueError(f"features must be finite with shape (n, 5), got shape {f.shape}")
    return f


def clipped_counts(features: np.ndarray) -> dict[str, int]:
    """How many runs :func:`terrain_physics` clips, per feature (only features with clips).

    ``features``: raw features, shape (5,) or (n, 5). A run counts for a feature when its value
    lies outside the physically valid range: below 0, hardness above 100, elasticity above 2,
    or a height whose amplitude exceeds :data:`MAX_AMPLITUDE`. Returns e.g.
    ``{"hardness": 12}``; ``{}`` when nothing is clipped.
    """
    from ..terrains import FEATURE_NAMES

    f = _as_features(features)
    upper = np.array([np.inf, np.inf, 100.0, 2.0, MAX_AMPLITUDE / HEIGHT_GAIN])
    out = ((f < 0.0) | (f > upper)).sum(axis=0)
    return {name: int(c) for name, c in zip(FEATURE_NAMES, out, strict=True) if c}


def terrain_physics(features: np.ndarray) -> dict[str, np.ndarray]:
    """Map raw terrain features onto MuJoCo floor parameters (table in the module docstring).

    Parameters
    ----------
    features : ndarray, shape (5,) or (n, 5)
        Raw features in :data:`~thesislib.terrains.FEATURE_NAMES` order (Table 4.3 units).

    Returns
    -------
    dict
        ``friction`` (n,) sliding friction; ``timeconst`` (n,) and ``dampratio`` (n,) of the
        floor's ``solref``; ``amplitude`` (n,) heightfield peak-to-peak height in metres.
        (Scalars become shape (1,).) Values outside the valid ranges are clipped (module
        docstring); :func:`clipped_counts` counts them.
    """
    f = _as_features(features)
    r, s, h, e, height = (np.clip(f[:, i], 0.0, None) for i in range(5))
    friction = (0.1 + 0.11 * r) / (1.0 + s / 10.0)
    tau = TAU_HARD + (TAU_SOFT - TAU_HARD) * (1.0 - np.clip(h, 0.0, 100.0) / 100.0)
    zeta = 1.0 - (1.0 - ZETA_ELASTIC) * np.clip(e, 0.0, 2.0) / 2.0
    amplitude = np.clip(HEIGHT_GAIN * height, 0.0, MAX_AMPLITUDE)
    return {
        "friction": friction,
        "timeconst": tau / zeta,
        "dampratio": zeta,
        "amplitude": amplitude,
    }
