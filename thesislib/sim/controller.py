"""The interface of a closed-loop gait controller (:class:`GaitController`) and the checks a
walk applies to one before it starts (:func:`controller_gaits`)."""

from __future__ import annotations

import numpy as np

from ..checks import check_index
from .course import CourseLayout

__all__ = ["GaitController", "controller_gaits"]


class GaitController:
    """The interface of a closed-loop gait controller for :func:`simulate_course`.

    The walk calls :meth:`check_layout` with the layout it walks and :meth:`reset` once, then
    after every tick :meth:`choose` with that tick's sensors (noise included), extra channels
    and CPG phase; it returns the (integer) index into :attr:`gaits` of the gait whose command
    the next tick sends. The CPG keeps its state across a switch and takes the new gait's
    weights.
    """

    gaits: tuple = ()
    initial: int = 0
    #: The layout a controller is bound to (e.g. an oracle reading the true terrain); None: any.
    layout = None

    def check_layout(self, layout: CourseLayout) -> None:
        """Refuse (``ValueError``) a layout the controller was not built for: by default any
        other than :attr:`layout`, when that is set."""
        bound = getattr(self, "layout", None)
        if bound is not None and bound != layout:
            raise ValueError(
                f"the controller ({type(self).__name__}) was built for another layout "
                f"(terrains {getattr(bound, 'terrains', bound)}, start "
                f"{getattr(bound, 'start', '?')}) than the walk's (terrains {layout.terrains}, "
                f"start {layout.start}): build it for this layout"
            )

    def reset(self) -> None:  # pragma: no cover - interface
        pass

    def choose(self, tick: int, values: np.ndarray, extras: dict, phase: float) -> int:
        raise NotImplementedError


def controller_gaits(controller, layout: CourseLayout) -> tuple:
    """The controller's gaits (checked), after checking its interface, initial gait and layout
    (:meth:`GaitController.check_layout`, or for a duck-typed controller the interface's default
    check of its ``layout`` attribute)."""
    from ..robot.gaits import get_gait

    missing = [k for k in ("gaits", "initial", "reset", "choose") if not hasattr(controller, k)]
    if missing:
        raise TypeError(
            f"controller must be a GaitController (gaits, initial, reset(), choose()); "
            f"{type(controller).__name__} lacks {missing}"
        )
    names = controller.gaits
    if isinstance(names, str) or not hasattr(names, "__iter__") or not len(names):
        raise ValueError(f"controller.gaits must be a non-empty sequence of gaits, got {names!r}")
    gaits = tuple(get_gait(g) for g in names)
    check_index(controller.initial, "controller.initial", len(gaits), "controller.gaits")
    check = getattr(controller, "check_layout", None)
    if check is not None:
        check(layout)
    else:  # a duck-typed controller: the interface's default check of its ``layout``
        GaitController.check_layout(controller, layout)
    return gaits
