"""Physics profiles: lpzrobots' world (the default) and the ``field`` profile (beyond the thesis).

:data:`PROFILES` names what :class:`~thesislib.sim.batch.RunOptions` ``physics`` may be:

- ``"lpzrobots"`` (:data:`DEFAULT_PROFILE`): the thesis's simulation as :mod:`.physics` and
  the robot's README emulate it, servos of 26.75 N m at any speed, soft ground a hard plane
  5 mm under the terrain mesh. Chapters 4-5 run on it; nothing here touches it.
- ``"field"``: datasheet servos and ground that yields, the two parts below;
  ``"field_servos"`` and ``"field_ground"`` switch one part on alone (the ablation).

**Datasheet servos** (:func:`servo_parameters`, :func:`apply_servos`). Every joint is the
EX-106+ of :data:`thesislib.robot.servo.SERVO` as a DC motor driven by a position loop whose
output voltage is clipped at the supply voltage ``V``. With the winding resistance ``R``, the
torque constant ``k_t`` and the back-EMF constant ``k_e`` (all at the output shaft, from the
datasheet's stall torque, stall current and no-load speed) the output torque is
``tau = (k_t / R) (clip(u, -V, V) - k_e omega)``: the loop's clipped command, in torque units
at most ``k_t V / R`` = the stall torque, minus a back-EMF damping of ``k_t k_e / R`` = stall
torque / no-load speed (1.144 N m s/rad). Saturated, the torque falls on the datasheet's line
from the stall torque (10.9 N m) at rest to 0 at the no-load speed (9.53 rad/s). In MuJoCo:

====================================  ========================================================
MuJoCo parameter                      what it is here
====================================  ========================================================
actuator ``forcerange``               +- the stall torque: the voltage clip (it clips the
                                      actuator's whole force, its ``kv`` term included, so the
                                      back-EMF cannot go there)
joint ``damping``                     the back-EMF, stall torque / no-load speed, outside the
                                      clip; ``implicitfast`` integrates it implicitly (stable at
                                      dt 0.01 s), and a saturated joint's discrete steady speed
                                      is exactly the line's
actuator ``kp``, ``kv``               the position loop, kept from the lpzrobots profile (the
                                      datasheet gives a compliance slope, not a torque gain;
                                      taken as one, ~325 N m/rad, the light FTi joint would
                                      ring at the step rate at dt 0.01 s: the robot's README)
the targets                           lpzrobots' unloaded servo path plus the loop's velocity
                                      feed-forward ``(damping / kp) x path speed``
                                      (:func:`feedforward`): unloaded, a joint follows the same
                                      path as on the lpzrobots profile; only the torque-speed
                                      line binds
``gear``, ``armature``                1 (the datasheet's constants are at the output shaft);
                                      the model's 0.002 kg m^2 (the datasheet gives no rotor
                                      inertia)
====================================  ========================================================

**Ground that yields** (:func:`ground_physics`, :func:`soil_contact`). The soft terrains of
:data:`TERRAIN_SOILS` sink under a foot by Bekker's pressure-sinkage law ``p = (k_c / b +
k_phi) z^n`` with the published parameters of :data:`SOILS` (the foot a circular plate of the
foot sphere's radius ``b``: Bekker's ``b`` of a circular plate is its radius, ``2 A / perimeter``
of the contact, as Project Chrono's SCM takes it). The foot's contact with the ground plane (the
soil's surface; the terrain mesh is not collided, as for lpzrobots' soft terrains) gets a
``solref`` / ``solimp`` whose static force equals the law over the feet's loads
(:data:`FIT_LOADS`): MuJoCo's static contact force at penetration ``r`` is
``K d(r)^2 r / ((1 - d(r)) A)`` (``A``: the contact's ``efc_diagA``, the inverse of the foot's
effective mass from ``body_invweight0``; ``K``: the direct-form stiffness over ``dmax^2``;
``d``: the impedance, ``dmin`` at 0 to ``dmax`` at the ``width``, MuJoCo's polynomial sigmoid),
so the impedance is fitted to the law with its width at the sinkage under the largest load
(:func:`fit_impedance`). The damping is critical (:data:`DAMPING_RATIO` 1): a foot that sinks
does not bounce back (no restitution), the loss sinkage costs. The hard terrains (concrete, wood,
ice, plastic and the rest not in :data:`TERRAIN_SOILS`) keep lpzrobots' contacts, and so does
the trunk. Never tuned to a gait or classification result: every number below cites its source.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np

from ..robot.servo import SERVO, ServoDatasheet

__all__ = [
    "PROFILES",
    "DEFAULT_PROFILE",
    "check_profile",
    "profile_parts",
    "Soil",
    "SOILS",
    "TERRAIN_SOILS",
    "check_soil_mapping",
    "FIT_LOADS",
    "OPERATING_LOAD",
    "MAX_OMEGA2",
    "DAMPING_RATIO",
    "FIT_TOLERANCE",
    "PLANE_HALF_DEPTH",
    "bekker_coefficient",
    "bekker_sinkage",
    "bekker_load",
    "impedance",
    "static_load",
    "fit_impedance",
    "soil_contact",
    "ground_physics",
    "servo_parameters",
    "apply_servos",
    "feedforward",
    "profile_fingerprint",
]

DEFAULT_PROFILE = "lpzrobots"
#: profile -> (datasheet servos, ground that yields)
_PARTS = {
    "lpzrobots": (False, False),
    "field": (True, True),
    "field_servos": (True, False),
    "field_ground": (False, True),
}
PROFILES: tuple[str, ...] = tuple(_PARTS)


def check_profile(name) -> str:
    """``name`` if it is one of :data:`PROFILES`, else a ``ValueError`` naming it."""
    if not isinstance(name, str) or name not in _PARTS:
        raise ValueError(f"unknown physics profile {name!r}; known: {', '.join(PROFILES)}")
    return name


def profile_parts(name) -> tuple[bool, bool]:
    """``(servos, ground)``: whether profile ``name`` has datasheet servos, yielding ground."""
    return _PARTS[check_profile(name)]


# ---------------------------------------------------------------------------------------------
# soils
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Soil:
    """A pressure-sinkage law ``p = (k_c / b + k_phi) z^n`` (SI units) and its source.

    Attributes
    ----------
    name, source : str
    n : float
        Sinkage exponent (> 0).
    k_c : float
        Cohesive modulus (N/m^(n+1), >= 0).
    k_phi : float
        Frictional modulus (N/m^(n+2), >= 0; ``k_c + k_phi > 0``).
    """

    name: str
    source: str
    n: float
    k_c: float
    k_phi: float

    def __post_init__(self):
        for k in ("n", "k_c", "k_phi"):
            v = getattr(self, k)
            ok = isinstance(v, int | float | np.floating) and not isinstance(v, bool)
            if not (ok and math.isfinite(v) and v >= 0):
                raise ValueError(f"soil {self.name!r}: {k} must be a finite number >= 0, got {v!r}")
        if self.n <= 0:
            raise ValueError(f"soil {self.name!r}: n must be > 0, got {self.n!r}")
        if self.k_c + self.k_phi <= 0:
            raise ValueError(f"soil {self.name!r}: k_c + k_phi must be > 0 (a soil that carries)")


_WONG = "Wong, Theory of Ground Vehicles (4th ed., 2008), Table 2.3 (Bekker's terrain values)"
#: Foam: Rogers PORON 4701-30 Very Soft urethane datasheet (ASTM D3574 compression force
#: deflection at 25 %, typical 34 kPa), as a linear layer (n = 1) of the thesis's simulated foam
#: height 0.05 m (main.cpp): k_phi = 34 kPa / (0.25 x 0.05 m)
_FOAM_CFD25, _FOAM_DEPTH = 34e3, 0.05

#: The soils of the mapped terrains (units SI: kN values of the table x 1e3).
SOILS: dict[str, Soil] = {
    "dry_sand": Soil("dry sand (Land Locomotion Lab)", _WONG, 1.1, 0.99e3, 1528.43e3),
    "clayey_soil_55": Soil(
        "clayey soil (Thailand), 55 % moisture", _WONG, 0.7, 16.03e3, 1262.53e3
    ),  # fmt: skip
    "sandy_loam_32": Soil("sandy loam (Hanamoto), 32 % moisture", _WONG, 0.5, 0.77e3, 51.91e3),
    "snow_us": Soil("snow (U.S.), Bekker", _WONG, 1.6, 4.37e3, 196.72e3),
    "foam": Soil(
        "urethane foam layer 0.05 m (PORON 4701-30)",
        "Rogers PORON 4701-30 Very Soft datasheet: compression force deflection 34 kPa at 25 %",
        1.0,
        0.0,
        _FOAM_CFD25 / (0.25 * _FOAM_DEPTH),
    ),
}

#: Terrain -> soil (the robot's README says why each): sand is dry sand; mud is wet clay (the
#: wettest clay of the table); swamp, softer than mud in Table 4.4 (hardness 0 against 0.005),
#: the wettest loam; snow Bekker's snow; foam its datasheet.
TERRAIN_SOILS: dict[str, str] = {
    "sand": "dry_sand",
    "mud": "clayey_soil_55",
    "swamp": "sandy_loam_32",
    "snow": "snow_us",
    "foam": "foam",
}

#: N, the static foot loads the impedance is fitted over: from a share of the weight on all six
#: feet and a trunk held by the servos (about 4 N) to a tripod's share with margin (21.9 N);
#: outside it the contact stays a spring (linear beyond the impedance's width)
FIT_LOADS = (4.0, 25.0)
#: N, the load at which the contact's natural frequency is set (a tripod's share of the weight,
#: :data:`thesislib.sim.physics.STANCE_LOAD`)
OPERATING_LOAD = 21.9
#: 1/s^2, the largest squared natural frequency of a foot's penetration at the operating load:
#: lpzrobots' mapping's contact stiffness (:data:`thesislib.sim.physics.CONTACT_K`, a time
#: constant 1 / sqrt(K) = 0.019 s ~ 2 dt, MuJoCo's rule for a stable soft constraint)
MAX_OMEGA2 = 2800.0
#: largest log-force error of an accepted impedance fit (5 %)
FIT_TOLERANCE = 0.05
DAMPING_RATIO = 1.0  # critical: a sinking foot does not bounce back (no restitution)
#: m, half the thickness of the ground box under a course patch on yielding ground (the plane's
#: box is 0.05 m in lpzrobots' profile; a foot sinks up to ~0.3 m into snow under 40 N)
PLANE_HALF_DEPTH = 0.5
_MIN_IMP, _MAX_IMP = 1e-4, 0.9999  # MuJoCo's mjMINIMP, mjMAXIMP


def check_soil_mapping(mapping) -> dict[str, str]:
    """A terrain -> soil mapping: every terrain one of the 14, every soil one of :data:`SOILS`
    (``ValueError`` naming the unknown one)."""
    from ..terrains import TERRAIN_NAMES

    if not isinstance(mapping, dict):
        raise TypeError(f"a soil mapping must be a dict terrain -> soil, got {type(mapping)}")
    for t, s in mapping.items():
        if t not in TERRAIN_NAMES:
            raise ValueError(f"soil mapping names unknown terrain {t!r}; known: "
                             f"{', '.join(TERRAIN_NAMES)}")  # fmt: skip
        if s not in SOILS:
            raise ValueError(f"soil mapping: terrain {t!r} maps to unknown soil {s!r}; known: "
                             f"{', '.join(SOILS)}")  # fmt: skip
    return dict(mapping)


check_soil_mapping(TERRAIN_SOILS)


def bekker_coefficient(soil: Soil, b: float) -> float:
    """``k_c / b + k_phi`` (N/m^(n+2)) for a plate of smaller dimension (radius) ``b`` (m)."""
    return soil.k_c / b + soil.k_phi


def bekker_sinkage(soil: Soil, load, b: float, area: float) -> np.ndarray:
    """Sinkage (m) of a plate of radius ``b`` and ``area`` under ``load`` (N): the law solved
    for ``z``."""
    p = np.asarray(load, dtype=float) / area
    return (p / bekker_coefficient(soil, b)) ** (1.0 / soil.n)


def bekker_load(soil: Soil, z, b: float, area: float) -> np.ndarray:
    """Load (N) that sinks the plate ``z`` (m)."""
    return area * bekker_coefficient(soil, b) * np.maximum(np.asarray(z, dtype=float), 0) ** soil.n


# ---------------------------------------------------------------------------------------------
# MuJoCo's soft contact
# ---------------------------------------------------------------------------------------------


def impedance(solimp, r) -> np.ndarray:
    """MuJoCo's impedance ``d`` at penetration ``r`` (m): ``dmin`` at 0 to ``dmax`` at ``width``
    along the polynomial sigmoid of ``(mid, power)`` (``engine_core_constraint.c``), clamped to
    [1e-4, 0.9999]."""
    dmin, dmax, width, mid, power = (float(v) for v in solimp)
    x = np.clip(np.asarray(r, dtype=float) / width, 0.0, 1.0)
    if power == 1:
        y = x
    else:
        a = 1.0 / mid ** (power - 1)
        b = 1.0 / (1 - mid) ** (power - 1)
        y = np.where(x <= mid, a * x**power, 1 - b * (1 - x) ** power)
    return np.clip(dmin + y * (dmax - dmin), _MIN_IMP, _MAX_IMP)


def static_load(solref, solimp, diag_a: float, r) -> np.ndarray:
    """MuJoCo's static normal force (N) of a direct-form contact (``solref = (-K, -B)``) at
    penetration ``r``: ``(K / dmax^2) d^2 r / ((1 - d) A)``, ``A`` the contact's ``efc_diagA``
    (checked against MuJoCo in ``tests/sim/test_profiles.py``)."""
    k = -float(solref[0]) / float(solimp[1]) ** 2
    d = impedance(solimp, r)
    return k * d**2 * np.asarray(r, dtype=float) / ((1 - d) * diag_a)


def _sigmoid(x, mid, power):
    if power == 1:
        return x
    a = 1.0 / mid ** (power - 1)
    b = 1.0 / (1 - mid) ** (power - 1)
    return np.where(x <= mid, a * x**power, 1 - b * (1 - x) ** power)


@functools.cache
def fit_impedance(soil: Soil, b: float, area: float, diag_a: float) -> tuple[tuple, tuple, float]:
    """The ``(solref, solimp)`` of a foot contact whose static force follows ``soil``'s law over
    :data:`FIT_LOADS`, and the largest relative error of the fit's sinkage there.

    For an effective stiffness ``K' = K / dmax^2`` the impedance that makes MuJoCo's static
    force equal the law at every penetration follows (:func:`static_load` solved for ``d``);
    MuJoCo's sigmoid is fitted to it (least squares for ``dmin``, ``dmax`` on a grid of ``mid``,
    ``power`` and ``K'``; ``width``: the sinkage under the largest load): the stiffest ``K'``
    whose best fit is within :data:`FIT_TOLERANCE` in log force, else the best fit. ``K'`` is
    bounded so that the penetration's
    natural frequency at :data:`OPERATING_LOAD` stays at most ``sqrt(MAX_OMEGA2)``. Damping:
    ``DAMPING_RATIO`` of critical. Deterministic (a fixed grid, no random search).
    """
    lo, hi = (float(bekker_sinkage(soil, f, b, area)) for f in FIT_LOADS)
    r = np.geomspace(lo, hi, 48)
    f_law = bekker_load(soil, r, b, area)
    s = f_law * diag_a / r  # static force per penetration, acceleration units
    z_op = float(bekker_sinkage(soil, OPERATING_LOAD, b, area))
    s_op = OPERATING_LOAD * diag_a / z_op
    x = r / hi
    best = None
    # the stiffest contact first (d_op^2 K' = s_op (1 - d_op) is the squared frequency): the
    # first K' whose fit is within FIT_TOLERANCE is kept (a softer one would only lag)
    d_lo = max(0.3, 1.0 - MAX_OMEGA2 / s_op)
    for d_op in np.linspace(d_lo, 0.99, 24):
        k_eff = s_op * (1 - d_op) / d_op**2
        if best is not None and best[0] <= FIT_TOLERANCE:
            break
        g = s / k_eff
        target = (-g + np.sqrt(g * g + 4 * g)) / 2  # d^2 / (1 - d) = g
        w = 2 / target + 1 / (1 - target)  # d log F / d d
        for power in (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0):
            for mid in (0.5,) if power == 1 else _MIDS:
                y = _sigmoid(x, mid, power)
                a = np.stack([1 - y, y], axis=1) * w[:, None]
                sol = np.linalg.lstsq(a, target * w, rcond=None)[0]
                dmin, dmax = (float(v) for v in np.clip(sol, 0.002, 0.995))
                d = np.clip(dmin + y * (dmax - dmin), _MIN_IMP, _MAX_IMP)
                err = float(np.max(np.abs(np.log(k_eff * d**2 * r / ((1 - d) * diag_a) / f_law))))
                if best is None or err < best[0]:
                    best = (err, k_eff, (dmin, dmax, hi, float(mid), power))
    _, k_eff, solimp = best
    dmax = solimp[1]
    solref = (-k_eff * dmax**2, -2 * DAMPING_RATIO * math.sqrt(k_eff) * dmax)
    return solref, solimp, _sinkage_error(soil, b, area, diag_a, solref, solimp)


_MIDS = tuple(float(v) for v in np.r_[0.01, 0.02, 0.03, np.linspace(0.05, 0.95, 19)])


def _sinkage_error(soil, b, area, diag_a, solref, solimp) -> float:
    """Largest relative sinkage error of the contact against the law over FIT_LOADS."""
    loads = np.geomspace(*FIT_LOADS, 24)
    want = bekker_sinkage(soil, loads, b, area)
    r = np.geomspace(want.min() / 4, want.max() * 4, 4000)
    f = static_load(solref, solimp, diag_a, r)
    got = np.interp(loads, np.maximum.accumulate(f), r)
    return float(np.max(np.abs(got / want - 1)))


def soil_contact(terrain: str, b: float, area: float, diag_a: float) -> dict:
    """``solref`` (2,), ``solimp`` (5,) and ``error`` of the foot contact on a mapped terrain
    (``KeyError`` naming an unmapped one)."""
    soil = SOILS[TERRAIN_SOILS[terrain]]
    solref, solimp, err = fit_impedance(soil, float(b), float(area), float(diag_a))
    return {"solref": np.array(solref), "solimp": np.array(solimp), "error": err}


def ground_physics(phys: dict, terrains, profile: str, foot: tuple[float, float, float]) -> dict:
    """``phys`` (:func:`~thesislib.sim.physics.terrain_physics` of runs or patches on
    ``terrains``, one name each) with yielding ground when ``profile`` has it: a mapped
    terrain's mesh is not collided (``supported`` False) and the feet's contact with the plane
    follows its soil (``foot_plane_solref``, ``foot_plane_solimp`` (n, 5)); unmapped terrains
    keep their contacts (their ``foot_plane_solimp`` is lpzrobots' ``(d, d, 0.001, 0.5, 2)``);
    ``yielding`` (n,) marks the mapped ones (a foot sunk deeper than its diameter is no failure
    there, :func:`~thesislib.sim.failures.check_runs`).
    ``foot``: the foot's ``(radius, area, efc_diagA)``. ``phys`` itself is not changed; for
    lpzrobots' profile it is returned as it is."""
    if not profile_parts(profile)[1]:
        return phys
    terrains = list(terrains)
    n = len(phys["supported"])
    if len(terrains) != n:
        raise ValueError(f"give one terrain per run: {len(terrains)} names, {n} runs")
    out = {k: np.array(v, copy=True) for k, v in phys.items()}
    imp = out["foot_plane_impedance"]
    solimp = np.stack([imp, imp, np.full(n, 0.001), np.full(n, 0.5), np.full(n, 2.0)], axis=1)
    for i, t in enumerate(terrains):
        if t in TERRAIN_SOILS:
            c = soil_contact(t, *foot)
            out["supported"][i] = False
            out["foot_plane_solref"][i] = c["solref"]
            solimp[i] = c["solimp"]
            out["foot_plane_impedance"][i] = c["solimp"][1]
    out["foot_plane_solimp"] = solimp
    out["yielding"] = np.array([t in TERRAIN_SOILS for t in terrains])
    out["plane_half_depth"] = np.full(n, PLANE_HALF_DEPTH)
    return out


# ---------------------------------------------------------------------------------------------
# servos
# ---------------------------------------------------------------------------------------------


def servo_parameters(servo: ServoDatasheet = SERVO) -> dict[str, float]:
    """``force_limit`` (N m, the stall torque: the loop's output clipped at the supply voltage,
    ``k_t V / R``) and ``damping`` (N m s/rad, the back-EMF ``k_t k_e / R`` = stall torque /
    no-load speed) of the datasheet's DC motor (module docstring)."""
    k_t, k_e, r = servo.torque_constant, servo.back_emf_constant, servo.resistance
    return {"force_limit": k_t * servo.voltage / r, "damping": k_t * k_e / r}


def apply_servos(model, base, profile: str) -> None:
    """Set the actuators' ``forcerange`` and the leg joints' ``damping`` of ``model`` (a copy of
    ``base.model`` or a course model with its actuators) for ``profile``: the datasheet's
    (:func:`servo_parameters`) or, without datasheet servos, the scene's own (restored: a
    runner's models are reused between batches)."""
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    if profile_parts(profile)[0]:
        p = servo_parameters()
        model.actuator_forcerange[:] = (-p["force_limit"], p["force_limit"])
        model.dof_damping[dofs] = p["damping"]
    else:
        ref = base.model
        ref_dofs = ref.jnt_dofadr[ref.actuator_trnid[:, 0]]
        model.actuator_forcerange[:] = ref.actuator_forcerange
        model.dof_damping[dofs] = ref.dof_damping[ref_dofs]


def feedforward(targets: np.ndarray, model, dt: float, start=None) -> np.ndarray:
    """Joint targets with the position loop's velocity feed-forward: ``q* + (damping / kp)
    dq*/dt`` (the back-EMF of the path, so that an unloaded joint follows ``q*``). ``targets``
    (..., n_steps, nu); ``start`` (..., nu): the path before the first step (default: the first
    target, no speed)."""
    kp = model.actuator_gainprm[:, 0]
    damp = model.dof_damping[model.jnt_dofadr[model.actuator_trnid[:, 0]]]
    prev = targets[..., :1, :] if start is None else np.broadcast_to(
        np.asarray(start, dtype=float)[..., None, :], targets[..., :1, :].shape)  # fmt: skip
    return targets + (damp / kp / dt) * np.diff(targets, axis=-2, prepend=prev)


def profile_fingerprint(profile: str) -> dict:
    """Everything a profile's results depend on beyond the lpzrobots scene: its parts and, per
    part, the constants (stored results of a field profile are keyed by it)."""
    servos, ground = profile_parts(profile)
    out: dict = {"profile": profile}
    if servos:
        out["servo"] = asdict(SERVO) | servo_parameters()
    if ground:
        out["soils"] = {t: asdict(SOILS[s]) for t, s in sorted(TERRAIN_SOILS.items())}
        out["fit"] = dict(loads=FIT_LOADS, op=OPERATING_LOAD, omega2=MAX_OMEGA2,
                          zeta=DAMPING_RATIO, depth=PLANE_HALF_DEPTH)  # fmt: skip
    return out
