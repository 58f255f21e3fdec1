"""The crossing recording's per-leg beliefs: one series per leg (the terrain index its latest
stride names), in a plot of their own (:func:`leg_belief_view`, :func:`send_leg_beliefs`)."""

from __future__ import annotations

import numpy as np

from .blueprints import palette_overrides, series_view
from .rrd import send_series

__all__ = ["leg_series", "leg_belief_view", "send_leg_beliefs"]


def leg_series(leg_beliefs, n_ticks: int) -> dict[str, np.ndarray]:
    """Per leg (``LEGS`` order), the terrain index its belief names, (n_ticks,) each with NaN
    where the leg has none. ``leg_beliefs``: (n_ticks, 6, n_classes), NaN rows for no belief."""
    from ...robot.sensors import LEGS

    B = np.asarray(leg_beliefs, dtype=float)
    if B.ndim != 3 or B.shape[:2] != (n_ticks, len(LEGS)):
        raise ValueError(f"leg_beliefs must be ({n_ticks}, {len(LEGS)}, n_classes), got {B.shape}")
    ok = np.isfinite(B).all(axis=2)
    idx = np.where(ok, np.nan_to_num(B).argmax(axis=2), -1).astype(float)
    idx[~ok] = np.nan
    return {leg: idx[:, k] for k, leg in enumerate(LEGS)}


def leg_belief_view(series: dict, height_px: float, axis_x, index_range=(0.0, 13.0)):
    """The plot of :func:`leg_series`'s series (``legs/<leg>``), on the terrain plot's index
    range (``index_range``: the lowest and highest terrain index shown there)."""
    names = [f"/legs/{leg}" for leg in series]
    lo, hi = index_range
    return series_view(
        "legs",
        "per leg: its last stride's terrain",
        "index, names in the course panel",
        values=[np.array([lo - 0.6, hi + 0.6])],
        n_entries=len(names),
        contents=[f"+ {n}" for n in names],
        height_px=height_px,
        axis_x=axis_x,
        overrides=palette_overrides(
            names, [f"leg {leg}" for leg in series], kind="points", offset=3
        ),
    )


def send_leg_beliefs(rec, time_fn, t_ticks: np.ndarray, series: dict) -> None:
    """Log :func:`leg_series`'s series on ``time_fn`` (ticks without a belief left out)."""
    for leg, v in series.items():
        has = np.isfinite(v)
        if has.any():
            send_series(rec, f"legs/{leg}", time_fn, t_ticks[has], v[has])
