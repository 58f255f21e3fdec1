"""Robot models (MJCF) used by the simulation, one folder per robot (MuJoCo Menagerie layout).

- ``amos2/amos2.xml``: the AMOS II hexapod (lpzrobots default configuration), see its README.
- ``amos2/scene.xml``: AMOS II on a heightfield floor whose parameters the simulation sets per run.
"""

from pathlib import Path

ROBOTS_DIR = Path(__file__).resolve().parent
AMOS2_DIR = ROBOTS_DIR / "amos2"
AMOS2_SCENE = AMOS2_DIR / "scene.xml"

__all__ = ["ROBOTS_DIR", "AMOS2_DIR", "AMOS2_SCENE"]
