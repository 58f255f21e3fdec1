"""Table 4.1 as data: AMOS II's 24 sensors, their groups and their normalisation ranges.

The 18 joint angles (joint type TC/CTr/FTi x leg Rf, Rm, Rh, Lf, Lm, Lh) come first, then the 6
foot contacts; the simulation returns its columns in this order and the model
(``amos2/amos2.xml``) declares its sensors in it. :func:`select_sensors` resolves a selection:
``"all"``, ``"angle"``, ``"foot"``, a joint type (``"TC"``/``"thoraco"``, ``"CTr"``/``"coxa"``,
``"FTi"``/``"femur"``), a leg (``"Rf"``, ``"Lm"``, ... i.e. side R/L and position f/m/h), a sensor
name such as ``"ATRf"``, or a list of those. :data:`SENSOR_RANGES` (the (min, max) of Eq 4.6 per
sensor) is read from the compiled model's joint limits on first use, so importing this module
stays cheap (no MuJoCo).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "SENSOR_NAMES",
    "SENSOR_TABLE",
    "SENSOR_GROUPS",
    "SENSOR_RANGES",
    "N_ANGLES",
    "JOINT_TYPES",
    "LEGS",
    "Sensor",
    "select_sensors",
    "sensor_index",
    "sensor_ranges",
]

# the scene whose joint limits give the ranges (= thesislib.robot.AMOS2_SCENE; spelled out here
# so that this module imports nothing from its package)
_SCENE = Path(__file__).resolve().parent / "amos2" / "scene.xml"

#: Table 4.1: the 24 sensors, in the thesis's order (18 angles TC/CTr/FTi x R f,m,h / L f,m,h,
#: then 6 foot contacts). The simulation returns its columns in this order.
SENSOR_NAMES: tuple[str, ...] = tuple(
    [f"A{j}{s}{p}" for j in ("T", "C", "F") for s in ("R", "L") for p in ("f", "m", "h")]
    + [f"F{s}{p}" for s in ("R", "L") for p in ("f", "m", "h")]
)

#: The joint angles are the first 18 sensors, the foot contacts the last 6.
N_ANGLES = 18

#: Joint types of Table 4.1: thoraco-coxal, coxa-trochanteral, femur-tibia.
JOINT_TYPES: tuple[str, ...] = ("TC", "CTr", "FTi")

_JOINT_ALIASES = {"TC": "T", "thoraco": "T", "CTr": "C", "coxa": "C", "FTi": "F", "femur": "F"}
_LEGS = [f"{s}{p}" for s in ("R", "L") for p in ("f", "m", "h")]

#: Legs: side R/L, position front/middle/hind.
LEGS: tuple[str, ...] = tuple(_LEGS)


@dataclass(frozen=True)
class Sensor:
    """One row of Table 4.1.

    Attributes
    ----------
    name : str
        ``"ATRf"`` ... ``"FLh"``.
    kind : str
        ``"angle"`` (joint angle, rad) or ``"foot"`` (foot contact, fraction of the weight).
    leg : str
        ``"Rf"`` ... ``"Lh"``.
    joint_type : str or None
        ``"TC"``, ``"CTr"`` or ``"FTi"`` for an angle sensor.
    joint : str or None
        The model's joint an angle sensor measures (``"TC_rf"``, ...), whose range is the
        sensor's normalisation range.
    site : str or None
        The model's foot site a contact sensor reads (``"foot_rf"``, ...).
    """

    name: str
    kind: str
    leg: str
    joint_type: str | None = None
    joint: str | None = None
    site: str | None = None


def _row(name: str) -> Sensor:
    leg = name[-2:]
    if name[0] == "A":
        jt = JOINT_TYPES["TCF".index(name[1])]
        return Sensor(name, "angle", leg, joint_type=jt, joint=f"{jt}_{leg.lower()}")
    return Sensor(name, "foot", leg, site=f"foot_{leg.lower()}")


#: Table 4.1, one :class:`Sensor` per column, in :data:`SENSOR_NAMES` order.
SENSOR_TABLE: tuple[Sensor, ...] = tuple(_row(n) for n in SENSOR_NAMES)

#: Named sensor groups (see module docstring).
SENSOR_GROUPS: dict[str, tuple[str, ...]] = {
    "all": SENSOR_NAMES,
    "angle": SENSOR_NAMES[:18],
    "foot": SENSOR_NAMES[18:],
    **{
        alias: tuple(n for n in SENSOR_NAMES[:18] if n[1] == code)
        for alias, code in _JOINT_ALIASES.items()
    },
    **{leg: tuple(n for n in SENSOR_NAMES if n.endswith(leg)) for leg in _LEGS},
}


def select_sensors(sensors: str | Sequence[str] = "all") -> list[int]:
    """Column indices (Table 4.1 order, no duplicates, sorted) for a sensor selection.

    Parameters
    ----------
    sensors : str or sequence of str
        A group name from :data:`SENSOR_GROUPS`, a sensor name from :data:`SENSOR_NAMES`, or a
        sequence of those.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the known ones) or an empty selection.
    """
    items = [sensors] if isinstance(sensors, str) else list(sensors)
    if not items:
        raise ValueError("empty sensor selection")
    chosen: set[str] = set()
    for item in items:
        if item in SENSOR_GROUPS:
            chosen.update(SENSOR_GROUPS[item])
        elif item in SENSOR_NAMES:
            chosen.add(item)
        else:
            raise ValueError(
                f"unknown sensor or group {item!r}; groups: {', '.join(SENSOR_GROUPS)}; "
                f"sensors: {', '.join(SENSOR_NAMES)}"
            )
    return sorted(SENSOR_NAMES.index(n) for n in chosen)


def sensor_index(name: str) -> int:
    """Column of one sensor (Table 4.1 order); ``ValueError`` naming the known ones if unknown."""
    if name not in SENSOR_NAMES:
        raise ValueError(f"unknown sensor {name!r}; known sensors: {', '.join(SENSOR_NAMES)}")
    return SENSOR_NAMES.index(name)


#: Per-sensor (min, max) for Eq 4.6, shape (24, 2): :func:`sensor_ranges`, computed on first
#: access (a module ``__getattr__``), not at import.
SENSOR_RANGES: np.ndarray


@functools.cache
def sensor_ranges() -> np.ndarray:
    """Per-sensor (min, max) for Eq 4.6, shape (24, 2), read-only (:data:`SENSOR_RANGES`).

    The 18 angles: the range of the joint each ``jointpos`` sensor of the compiled scene
    measures, in radians (TC +-70 deg front/hind, +-60 deg middle; CTr +-75 deg; FTi 20..130
    deg); the 6 foot contacts: (0, 1). Compiles the model once per process (imports MuJoCo).
    """
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(_SCENE))
    rng = []
    for name in SENSOR_NAMES[:N_ANGLES]:
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
        jid = m.sensor_objid[sid]
        rng.append(tuple(float(v) for v in m.jnt_range[jid]))
    rng += [(0.0, 1.0)] * (len(SENSOR_NAMES) - N_ANGLES)
    out = np.array(rng)
    out.setflags(write=False)
    return out


def __getattr__(name: str):
    # SENSOR_RANGES is computed on first access (PEP 562), not at import
    if name == "SENSOR_RANGES":
        return sensor_ranges()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
