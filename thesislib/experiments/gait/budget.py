"""Every count of the gait study per scale, and its seeds (nothing else sets one).

:data:`GAIT_BUDGETS` / :func:`gait_budget`: the terrains, the search (an initial population of
the CPG's gait parameters, then a small evolution strategy per terrain), the candidate gaits
walked long (>= 40 s, >= 10 seeds per terrain and gait at full scale), the mission courses and
the ablation's walks.
The seed bases keep every stage's walks apart (a walk's seed is its base plus its index), so no
two stages ever walk the same seed and the bench's fresh courses are never the notebook's.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...checks import check_count, check_names, check_number, check_vector
from ...config import get_scale
from ...robot.gaits import GAITS
from ...terrains import TERRAIN_NAMES, check_terrain

__all__ = [
    "GaitBudget",
    "GAIT_BUDGETS",
    "gait_budget",
    "DEFAULT_GAIT",
    "SETTLE",
    "SEARCH_SEED",
    "LONG_SEED",
    "MISSION_SEED",
    "BENCH_SEED",
]

DEFAULT_GAIT = "tripod"  # Table 4.2's controller: what the thesis walks
SETTLE = 2.0  # s at the start of every walk not counted (the drop and the first steps)
SEARCH_SEED = 20_000  # the search's walks: one seed per terrain, shared by every candidate
LONG_SEED = 40_000  # the long walks of the candidate gaits (+ 1000 x terrain index + walk)
MISSION_SEED = 60_000  # the notebook's mission courses
BENCH_SEED = 70_000  # bench/gait.py's fresh courses: + 1000 x (THESIS_BENCH_SEED + 1) + course


@dataclass(frozen=True)
class GaitBudget:
    """Every count of the gait study at one scale.

    Attributes
    ----------
    name : str
    terrains : tuple of str
        The terrains of the study (all 14 at full scale).
    named_gaits : tuple of str
        Gaits of :data:`~thesislib.robot.gaits.GAITS` in the search's initial population.
    initial : int
        Latin-hypercube samples of the gait space in the initial population.
    search_duration : float
        Seconds counted per search walk (after :data:`SETTLE`).
    parents, children, generations : int
        The evolution strategy per objective: the ``parents`` best, ``children`` mutants a
        generation, ``generations`` rounds.
    screen, screen_seeds : int
        Gaits screened (the terrains' search winners, then the best single gaits) and the extra
        search walks each takes on every terrain before the candidates are picked.
    candidates : int
        Gaits walked long on every terrain (the default tripod, the search's best single gait
        and the gaits that lower the per-terrain choice's cost most).
    seeds : int
        Long walks per terrain and candidate gait.
    duration : float
        Seconds counted per long walk (after :data:`SETTLE`).
    piece : float
        Seconds per piece the long walks are cut into as training runs of each gait's online
        classifier.
    courses, course_patches : int
        Mission courses of the controller comparison, and patches per course.
    dwells : tuple of float
        Dwell times (s) of the switching controller on the missions (its default,
        :data:`~.controllers.DWELL`, among them; the others show the sensitivity).
    ablation_seeds : int
        Long walks per terrain and candidate gait on each profile of the ablation
        (:func:`~.profiles.ablation`; the field profile's own long walks are reused).
    """

    name: str
    terrains: tuple
    named_gaits: tuple
    initial: int
    search_duration: float
    parents: int
    children: int
    generations: int
    screen: int
    screen_seeds: int
    candidates: int
    seeds: int
    duration: float
    piece: float
    courses: int
    course_patches: int
    dwells: tuple = (4.0,)
    ablation_seeds: int = 2

    def __post_init__(self):
        # sequences of names and of numbers: a string is not read as its letters, nor is a
        # single number taken for a sequence (dwells=4.0)
        terrains = check_names(self.terrains, "terrains", what="terrain names")
        for t in terrains:
            check_terrain(t)
        if len(set(terrains)) < 2:
            raise ValueError(f"terrains needs at least 2 distinct terrains, got {self.terrains}")
        for g in check_names(self.named_gaits, "named_gaits", what="gait names"):
            if g not in GAITS:
                raise ValueError(f"unknown gait {g!r} in named_gaits; known: {', '.join(GAITS)}")
        check_vector(self.dwells, "dwells", minimum=0.0, maximum=600.0,
                     hint="the switching controller's dwell times (s)")  # fmt: skip
        if DEFAULT_GAIT not in self.named_gaits:
            raise ValueError(f"named_gaits must contain the default gait {DEFAULT_GAIT!r}")
        for k in ("initial", "parents", "children", "seeds", "courses", "course_patches",
                  "screen", "screen_seeds", "ablation_seeds"):  # fmt: skip
            check_count(getattr(self, k), k)
        check_count(self.generations, "generations", 0)
        check_count(self.candidates, "candidates", 2)
        for k in ("search_duration", "duration", "piece"):
            check_number(getattr(self, k), k, 1.0, 600.0)
        if self.piece > self.duration + SETTLE:
            raise ValueError(f"piece ({self.piece} s) must fit in a walk ({self.duration} s)")


GAIT_BUDGETS: dict[str, GaitBudget] = {
    "quick": GaitBudget(
        name="quick",
        terrains=("concrete", "ice", "mud", "grass"),
        named_gaits=("tripod", "tripod_long"),
        initial=2,
        search_duration=6.0,
        parents=1,
        children=2,
        generations=1,
        screen=3,
        screen_seeds=1,
        candidates=3,
        seeds=5,
        duration=10.0,
        piece=6.0,
        courses=2,
        course_patches=2,
    ),
    # sized for notebook 12 on two physics profiles plus the ablation (issue 33; before it, one
    # profile: initial 24, 3 parents x 6 children, 16 screened with 2 seeds, 5 candidates,
    # 10 x 60 s long walks, 20 courses, dwells 0 / 4 / 12 s: 743 s of CPU)
    "full": GaitBudget(
        name="full",
        terrains=TERRAIN_NAMES,
        named_gaits=tuple(GAITS),
        initial=16,
        search_duration=15.0,
        parents=2,
        children=4,
        generations=2,
        screen=10,
        screen_seeds=1,
        candidates=4,
        seeds=10,
        duration=40.0,
        piece=20.0,
        courses=16,
        course_patches=4,
        dwells=(4.0, 12.0),
        ablation_seeds=4,
    ),
}


def gait_budget(scale=None) -> GaitBudget:
    """The :class:`GaitBudget` of ``scale`` (a name or a Scale; default ``$SCALE``)."""
    name = getattr(scale, "name", scale)
    return GAIT_BUDGETS[get_scale(name).name]
