"""The electrical power of AMOS II's joint servos, from a servo datasheet (beyond the thesis).

Section 4.2.3 gives saving energy as the reason to classify terrain; what a battery pays is the
servos' electrical power, not the joints' mechanical work. Each of the 18 joints is a geared DC
motor behind an H-bridge. With the output torque ``tau`` (N m) and the joint speed ``omega``
(rad/s) of every physics step, one servo draws

- copper loss ``P_cu = tau^2 R / k_t^2`` (the winding and driver resistance ``R``; the current
  is ``tau / k_t``): holding a load costs power even when nothing moves;
- the mechanical power drawn, ``P_m = max(tau omega, 0) k_e / k_t``: the back-EMF times the
  current, i.e. the mechanical power over the gear efficiency ``eta = k_t / k_e``; negative work
  (the load drives the joint) is not credited: the energy the load puts in is dissipated in the
  servo, none flows back to the battery (its copper loss is still paid);
- the electronics' idle power ``P_idle = V I_standby`` (the servo's controller, always on).

Every constant comes from one datasheet (:class:`ServoDatasheet`): the supply voltage ``V``,
the stall torque and stall current at ``V`` (``R = V / I_stall``, ``k_t = tau_stall /
I_stall``, both at the output shaft, so the gear's friction at stall is in ``k_t``), the
no-load speed (``k_e = V / omega_0``) and the standby current.

**Which servo.** The thesis says only that AMOS II's joints are "standard servo motors"
(section 4.2.1). No datasheet of AMOS II's own servos with a stall current or a winding
resistance (what a copper loss needs) is among the sources this project could reach, so the
constants come from the nearest documented equivalent (:data:`SERVO`): the ROBOTIS Dynamixel
EX-106+ of the ROBOTIS e-manual (https://emanual.robotis.com/docs/en/dxl/ex/ex-106+), a geared
DC servo whose page gives every number the model needs at one operating point. It was chosen,
before any gait was compared, for the size the simulated robot asks for: its stall torque
(10.9 N m) covers the joint torques of the default tripod as first measured (20 s probes on five
terrains: 99th percentile of |tau| 2.4-10.7 N m) and its no-load speed (91 rpm = 9.5 rad/s) is
about lpzrobots' servo speed (1.7 x 1.961 pi = 10.5 rad/s,
:data:`thesislib.sim.model.MAX_JOINT_SPEED`). The long walks of notebook 12 later showed that
on grass and rock the tripod's joints ask 14-16 N m at the 99th percentile (2.4-7.7 N m on the
other 12 terrains): there the simulated servos (lpzrobots' 26.75 N m ones) give more than a real
EX-106+ could and the model extrapolates; :func:`beyond_envelope` measures how often. The
constants are never tuned to a gait result.

Not modelled: the robot's main electronics (a computer, sensors) beyond the servos' own, the
battery's and the wiring's losses, the no-load current of a running gear train, and the
winding's resistance rising as it heats.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import check_array, check_number, check_type

__all__ = [
    "ServoDatasheet",
    "EX_106_PLUS",
    "SERVO",
    "servo_power",
    "beyond_envelope",
    "N_SERVOS",
]

N_SERVOS = 18  # the leg joints (the backbone joint is rigid in the model, README of amos2/)


@dataclass(frozen=True)
class ServoDatasheet:
    """The constants of one servo's datasheet (module docstring).

    Attributes
    ----------
    name : str
    source : str
        Where the numbers are published.
    voltage : float
        Supply voltage of the operating point (V).
    stall_torque : float
        Output torque at stall at ``voltage`` (N m).
    stall_current : float
        Current at stall at ``voltage`` (A).
    no_load_speed : float
        Output speed without load at ``voltage`` (rad/s).
    standby_current : float
        Current of a powered servo that holds no load (A).
    """

    name: str
    source: str
    voltage: float
    stall_torque: float
    stall_current: float
    no_load_speed: float
    standby_current: float

    def __post_init__(self):
        # (bools are no numbers: voltage=True is not 1 V; numpy numbers are: np.float32(18.5))
        check_type(self.name, "a servo's name", str, "a string")
        check_type(self.source, f"servo {self.name!r}: source", str, "a string (where published)")
        for k in ("voltage", "stall_torque", "stall_current", "no_load_speed"):
            check_number(getattr(self, k), f"servo {self.name!r}: {k}", above=0.0)
        check_number(self.standby_current, f"servo {self.name!r}: standby_current", 0.0)

    @property
    def resistance(self) -> float:
        """Winding plus driver resistance ``V / I_stall`` (ohm)."""
        return self.voltage / self.stall_current

    @property
    def torque_constant(self) -> float:
        """Output torque per ampere ``tau_stall / I_stall`` (N m / A)."""
        return self.stall_torque / self.stall_current

    @property
    def back_emf_constant(self) -> float:
        """Back-EMF per output speed ``V / omega_0`` (V s / rad)."""
        return self.voltage / self.no_load_speed

    @property
    def gear_efficiency(self) -> float:
        """``k_t / k_e``: the share of the motor's converted power that reaches the output."""
        return self.torque_constant / self.back_emf_constant

    @property
    def copper_coefficient(self) -> float:
        """``R / k_t^2``: copper loss per squared output torque (W / (N m)^2)."""
        return self.resistance / self.torque_constant**2

    @property
    def idle_power(self) -> float:
        """``V I_standby`` (W per servo)."""
        return self.voltage * self.standby_current


#: ROBOTIS Dynamixel EX-106+, e-manual (https://emanual.robotis.com/docs/en/dxl/ex/ex-106+):
#: stall torque 10.9 N m at 18.5 V and 7 A, no-load speed 91 rpm at 18.5 V, standby current
#: 55 mA. Derived: R 2.64 ohm, k_t 1.557 N m/A, k_e 1.941 V s/rad, gear efficiency 0.80, copper
#: coefficient 1.09 W/(N m)^2, idle 1.02 W a servo (18.3 W for 18).
EX_106_PLUS = ServoDatasheet(
    name="Dynamixel EX-106+",
    source="https://emanual.robotis.com/docs/en/dxl/ex/ex-106+",
    voltage=18.5,
    stall_torque=10.9,
    stall_current=7.0,
    no_load_speed=91.0 * 2.0 * np.pi / 60.0,
    standby_current=0.055,
)

#: The servo of every joint (module docstring: the nearest documented equivalent).
SERVO = EX_106_PLUS


def _operating_points(torque, velocity, servo) -> tuple[np.ndarray, np.ndarray]:
    """Torques and speeds as finite float arrays of one shape, and a servo datasheet."""
    check_type(
        servo, "servo", ServoDatasheet, "a ServoDatasheet (e.g. thesislib.robot.servo.SERVO)"
    )
    tau = check_array(torque, "torque", hint="output torques (N m)")
    omega = check_array(velocity, "velocity", hint="joint speeds (rad/s)")
    if tau.shape != omega.shape:
        raise ValueError(
            f"torque and velocity must have the same shape, got {tau.shape}, {omega.shape}"
        )
    return tau, omega


def servo_power(torque, velocity, servo: ServoDatasheet = SERVO) -> dict[str, np.ndarray]:
    """Electrical power of servos at output torques and joint speeds (module docstring).

    Parameters
    ----------
    torque : array_like, shape (..., n_joints)
        Output torque of each joint (N m).
    velocity : array_like, same shape
        Joint speed (rad/s).
    servo : ServoDatasheet

    Returns
    -------
    dict of str -> ndarray, shape (...,)
        ``copper``, ``motion`` and ``idle`` (W, summed over the joints) and ``total``.
    """
    tau, omega = _operating_points(torque, velocity, servo)
    if tau.ndim < 1:
        raise ValueError(
            f"torque and velocity must have the shape (..., n_joints), got {tau.shape}"
        )
    copper = (tau**2).sum(axis=-1) * servo.copper_coefficient
    motion = np.maximum(tau * omega, 0.0).sum(axis=-1) / servo.gear_efficiency
    idle = np.full(copper.shape, servo.idle_power * tau.shape[-1])
    return {"copper": copper, "motion": motion, "idle": idle, "total": copper + motion + idle}


def beyond_envelope(
    torque, velocity, servo: ServoDatasheet = SERVO, tolerance: float = 0.0
) -> np.ndarray:
    """Whether each joint's operating point lies beyond the servo's torque-speed line at its
    supply voltage: the voltage it needs, ``|tau| R / k_t + sign(tau omega) k_e |omega|``,
    exceeds ``V`` (a real servo of the datasheet could not follow there; the simulated servos,
    lpzrobots' 26.75 N m ones, can, and the power model extrapolates). Same shapes as
    :func:`servo_power`'s inputs; returns a bool array of that shape. ``tolerance``: a share of
    ``V`` a point may exceed it by (the field profile's servos run exactly on the line when
    saturated: rounding must not count as beyond it)."""
    tau, omega = _operating_points(torque, velocity, servo)  # NaN is no point inside
    need = np.abs(tau) * servo.resistance / servo.torque_constant + np.sign(
        tau * omega
    ) * servo.back_emf_constant * np.abs(omega)
    return need > servo.voltage * (1.0 + tolerance)
