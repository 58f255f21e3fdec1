"""The robot: AMOS II's MuJoCo model, its sensors (Table 4.1) and its controller (the CPG).

``amos2/amos2.xml`` is the AMOS II hexapod (lpzrobots default configuration, see its README) and
``amos2/scene.xml`` puts it on the heightfield floor whose parameters the simulation sets per run
(MuJoCo Menagerie layout, one folder per robot). :mod:`thesislib.robot.sensors` holds the sensor
table (names, groups, normalisation ranges) and :mod:`thesislib.robot.cpg` the 2-neuron CPG of
the tripod gait (Table 4.2). Importing this package does not import MuJoCo.
"""

from pathlib import Path

from .sensors import (
    JOINT_TYPES,
    LEGS,
    N_ANGLES,
    SENSOR_GROUPS,
    SENSOR_NAMES,
    SENSOR_TABLE,
    Sensor,
    select_sensors,
    sensor_index,
    sensor_ranges,
)

ROBOT_DIR = Path(__file__).resolve().parent
AMOS2_DIR = ROBOT_DIR / "amos2"
AMOS2_SCENE = AMOS2_DIR / "scene.xml"

__all__ = [
    "ROBOT_DIR",
    "AMOS2_DIR",
    "AMOS2_SCENE",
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


def __getattr__(name: str):
    # SENSOR_RANGES compiles the model (MuJoCo) on first access only (PEP 562)
    if name == "SENSOR_RANGES":
        return sensor_ranges()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
