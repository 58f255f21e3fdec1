"""Gaits from the same 2-neuron CPG (beyond the thesis, which walks the tripod of Table 4.2 only).

A :class:`Gait` changes three things of section 4.2.3's controller:

- the **frequency**: the CPG's weights are an SO(2) rotation, ``W = alpha [[cos phi, sin phi],
  [-sin phi, cos phi]]`` (Table 4.2: ``alpha = |(1.4, 0.4)| = 1.456``, ``phi = atan(0.4 / 1.4)
  = 0.278 rad``); ``frequency`` multiplies ``phi`` at fixed ``alpha`` (0.7: a period of 48 control
  steps, 1.0: 26.6, 1.6: 14.8; below about 0.6 the network stops oscillating);
- the **amplitudes** ``p1`` (TC swing) and ``p2`` (CTr lift) of Fig 4.7;
- the **pattern**: a phase offset per leg (a fraction of a period, :data:`LEG_ORDER`). A leg's
  commands follow the CPG's output vector ``(o1, o2)`` rotated back by its offset, so an offset
  of one half is the sign flip of the tripod (:func:`~thesislib.robot.cpg.tripod_commands`
  exactly) and other offsets give other patterns: the tetrapod (three pairs a third of a period
  apart) and a wave (six legs a sixth apart, back to front on each side). The CPG's output is
  nearly circular (radius 0.86-1.1), so a rotation is a phase shift.

:data:`GAITS` holds the gaits the gait-choice study compares; ``GAITS["tripod"]`` is the
thesis's controller.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..checks import check_array, check_number, check_vector
from .cpg import LEG_ORDER, TABLE_4_2, CPGParams

__all__ = ["Gait", "GAITS", "TRIPOD_OFFSETS", "TETRAPOD_OFFSETS", "WAVE_OFFSETS", "get_gait"]

#: Tripod (Fig 4.7): RF, LM, RH in phase; LF, RM, LH half a period later.
TRIPOD_OFFSETS = (0.0, 0.5, 0.0, 0.5, 0.0, 0.5)
#: Tetrapod: pairs (RH, LM), (RM, LF), (RF, LH) a third of a period apart.
TETRAPOD_OFFSETS = (2 / 3, 1 / 3, 0.0, 1 / 3, 0.0, 2 / 3)
#: Wave: RH, RM, RF, LH, LM, LF, each a sixth of a period after the one before.
WAVE_OFFSETS = (2 / 6, 1 / 6, 0.0, 5 / 6, 4 / 6, 3 / 6)

_ALPHA = float(np.hypot(TABLE_4_2.w11, TABLE_4_2.w12))
_PHI = float(np.arctan2(TABLE_4_2.w12, TABLE_4_2.w11))


@dataclass(frozen=True)
class Gait:
    """A gait of the CPG controller (module docstring).

    Attributes
    ----------
    name : str
    frequency : float
        Multiplier of the CPG's rotation angle (Table 4.2: 1).
    p1, p2 : float
        TC and CTr command scaling (Table 4.2: 0.35, 0.3).
    offsets : tuple of 6 float
        Phase offset of each leg of :data:`LEG_ORDER`, in periods.
    """

    name: str
    frequency: float = 1.0
    p1: float = TABLE_4_2.p1
    p2: float = TABLE_4_2.p2
    offsets: tuple = TRIPOD_OFFSETS

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"a gait's name must be a string, got {self.name!r}")
        if not self.name.strip():
            raise ValueError(f"a gait's name must not be empty, got {self.name!r}")
        check_number(
            self.frequency, f"gait {self.name!r}: frequency", 0.6, 2.5,
            hint="a multiple of Table 4.2's CPG frequency; below 0.6 the CPG does not oscillate",
        )  # fmt: skip
        for k in ("p1", "p2"):
            check_number(
                getattr(self, k), f"gait {self.name!r}: {k}", maximum=1.0, above=0.0,
                hint="a motor command scaling (Table 4.2: p1 0.35, p2 0.3)",
            )  # fmt: skip
        off = check_vector(
            self.offsets, f"gait {self.name!r}: offsets", len(LEG_ORDER),
            hint=f"one phase offset (in periods) per leg of {LEG_ORDER}",
        )  # fmt: skip
        object.__setattr__(self, "offsets", off)

    @property
    def cpg(self) -> CPGParams:
        """The CPG of this gait: Table 4.2's initial state and ``alpha``, ``phi * frequency``."""
        if self.frequency == 1.0:
            return replace(TABLE_4_2, p1=self.p1, p2=self.p2)
        phi = _PHI * self.frequency
        c, s = _ALPHA * np.cos(phi), _ALPHA * np.sin(phi)
        c, s = float(c), float(s)
        return CPGParams(w11=c, w12=s, w21=-s, w22=c, p1=self.p1, p2=self.p2)

    def commands(self, outputs: np.ndarray) -> np.ndarray:
        """Motor commands (n, 18) from CPG outputs (n, 2): per leg, ``(o1, o2)`` rotated back
        (delayed) by the leg's offset, TC = ``p1 o1'``, CTr = ``p2 o2'``, FTi 0 (the actuator order)."""
        # finite: a NaN output would pass the clip below and command NaN to every joint
        o = check_array(outputs, "outputs", shape=(None, 2), hint="CPG outputs (o1, o2) per tick")
        # Table 4.2's weights turn (o1, o2) clockwise: turning a leg's copy anticlockwise by its
        # offset delays it by that share of a period
        ang = 2 * np.pi * np.asarray(self.offsets)
        c = np.round(np.cos(ang), 15)  # exact +-1 and 0 for the tripod's offsets
        s = np.round(np.sin(ang), 15)
        o1 = o[:, :1] * c - o[:, 1:] * s
        o2 = o[:, :1] * s + o[:, 1:] * c
        tc, ctr = self.p1 * o1, self.p2 * o2
        return np.clip(np.concatenate([tc, ctr, np.zeros_like(tc)], axis=1), -1.0, 1.0)


GAITS: dict[str, Gait] = {
    g.name: g
    for g in (
        Gait("tripod"),
        Gait("tripod_slow", frequency=0.7),
        Gait("tripod_fast", frequency=1.6),
        Gait("tripod_long", p1=0.5),
        Gait("tripod_high", p2=0.45),
        Gait("tetrapod", offsets=TETRAPOD_OFFSETS),
        Gait("wave", offsets=WAVE_OFFSETS),
    )
}
"""The gaits of the gait-choice study; ``"tripod"`` is Table 4.2's controller."""


def get_gait(gait) -> Gait:
    """A :class:`Gait`, or the one of :data:`GAITS` named ``gait`` (ValueError listing them)."""
    if isinstance(gait, Gait):
        return gait
    if not isinstance(gait, str) or gait not in GAITS:
        raise ValueError(f"unknown gait {gait!r}; known: {', '.join(GAITS)}")
    return GAITS[gait]
