"""Rerun view of a pruning run (the thesis's live GUI, section 3.3): :func:`record_pruning`.

One network drawing per step on the ``pruning_step`` timeline (lines vanish as synapses are
removed, dead neurons disappear; drawn with
:mod:`~thesislib.viz.recording.network_views`), Table 5.2's values as series (synapse
counts as log10), every step marked accepted or rejected and written to a text log with the
live structure.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .network_views import (
    ACCEPTED_RGB8,
    ACCURACY_UNIT,
    GREY_RGB8,
    LOG_COUNT_UNIT,
    NETWORK_BOUNDS,
    REJECTED_RGB8,
    log_network,
)
from .rrd import (
    PALETTE_RGB8,
    blueprint,
    check_rrd_path,
    fixed_view_2d,
    recording,
    send_series,
    sequence_axis,
    series_view,
    stack_shares,
    view_height_px,
)

__all__ = ["record_pruning"]

LATEST_STEPS = 12
"""The steps panel shows the latest this many steps, newest first."""


def _status(history) -> list[str]:
    """Per history row: ``"initial"`` (step 0), ``"accepted"``, ``"rejected"`` or ``""``
    (no ``retrained`` column)."""
    import pandas as pd

    if "retrained" not in history.columns:
        return ["initial"] + [""] * (len(history) - 1)
    out = []
    for k, ok in enumerate(history["retrained"].astype("boolean")):
        if k == 0:
            out.append("initial")
        elif pd.isna(ok):
            out.append("")
        else:
            out.append("accepted" if bool(ok) else "rejected")
    return out


def _step_message(k: int, status: str, row, net) -> str:
    """The text log line of pruning step ``k`` (``net`` = the network after the step)."""
    import pandas as pd

    live = [int(v) for v in net.live_structure()]
    now = f"{live}, {int(net.n_synapses)} synapses"

    def get(col):
        v = row.get(col)
        return None if v is None or (np.ndim(v) == 0 and pd.isna(v)) else v

    if status == "initial":
        acc = get("validation accuracy")
        acc = f", validation accuracy {float(acc):.3f}" if acc is not None else ""
        return f"step 0: trained dense network {now}{acc}"
    head = f"step {k}"
    if get("level") is not None:
        head += f" (percentile level {float(get('level')):g})"
    if status:
        head += f": {status.upper()}"
    cand = []
    if get("synapses removed") is not None:
        cand.append(f"removed {int(get('synapses removed'))} synapses")
    if get("structure") is not None and get("synapses left") is not None:
        cand.append(f"candidate {get('structure')} with {int(get('synapses left'))} synapses")
    if get("validation accuracy") is not None:
        acc = f"validation accuracy {float(get('validation accuracy')):.3f}"
        if get("epochs to retrain") is not None:
            acc += f" after {int(get('epochs to retrain'))} retraining epochs"
        cand.append(acc)
    if cand:
        head += ": " + ", ".join(cand)
    kept = {"accepted": "network now", "rejected": "network stays"}.get(status, "network")
    return f"{head}; {kept} {now}"


def record_pruning(steps: Sequence, history, path: str | Path, recording_id: str = "pruning"):
    """Record a pruning run: one network drawing per step on the ``pruning_step`` timeline.

    Parameters
    ----------
    steps : sequence of FeedForwardNetwork
        The network after each history row (step 0 = the trained dense net; after a rejected
        step, the unchanged accepted one).
    history : pandas.DataFrame
        :func:`thesislib.pruning.prune`'s history; its numeric columns become series.
    path : path of the ``.rrd`` file

    Logged (``pruning_step`` timeline): the accepted network's drawing (``network/...``) and
    live structure (``network/structure``); Table 5.2's candidate counts (synapse counts as
    log10, so the late steps from tens to a few synapses stay readable) and accuracies
    (``pruning/synapses/synapses_left``, ``pruning/neurons/input_neurons_left``,
    ``pruning/accuracy/{after_pruning,validation,test}``) beside the accepted network's
    (``pruning/synapses/accepted_net``, ``pruning/neurons/accepted_net``,
    ``pruning/accuracy/accepted_net``); markers of the accepted and rejected steps
    (``pruning/accuracy/accepted_step``, ``pruning/accuracy/rejected_step``,
    ``pruning/synapses/rejected_step``); and one text log line per step saying whether it was
    accepted or rejected, with the candidate's and the kept network's structure
    (``pruning/log``, ``rr.TextLog``; shown as ``pruning/steps``, the latest steps newest
    first, wrapped). Input neuron counts are plotted as log10 too.

    Returns
    -------
    pandas.DataFrame : the logged series (one row per step), and each step's ``status``
    (``"initial"``, ``"accepted"``, ``"rejected"``).
    """
    import pandas as pd
    import rerun as rr
    import rerun.blueprint as rrb

    if len(steps) != len(history):
        raise ValueError(f"{len(steps)} networks for {len(history)} history rows")
    path = check_rrd_path(path)
    hist = history.reset_index(drop=True)
    status = _status(hist)
    with recording("thesislib_pruning", path, recording_id) as rec:
        shown: list[str] = []
        for k, net in enumerate(steps):
            rec.set_time("pruning_step", sequence=k)
            log_network(rec, "network", net)
            rec.log("network/structure", rr.TextDocument(str(net.live_structure())))
            colour = {"accepted": ACCEPTED_RGB8, "rejected": REJECTED_RGB8}.get(status[k])
            message = _step_message(k, status[k], hist.iloc[k], net)
            rec.log(
                "pruning/log",
                rr.TextLog(
                    message, level="WARN" if status[k] == "rejected" else "INFO", color=colour
                ),
            )
            # the same lines, newest first, wrapped: a long line is never cut at the panel's edge
            shown.insert(0, f"- {message}")
            rec.log("pruning/steps", rr.TextDocument("\n".join(shown[:LATEST_STEPS]),
                                                     media_type="text/markdown"))  # fmt: skip
        ps = lambda t: rr.TimeColumn("pruning_step", sequence=t)  # noqa: E731
        steps_idx = np.arange(len(hist))
        # Table 5.2's rows describe each step's candidate (accepted or not); the drawing is the
        # network accepted after the step, whose size is logged beside them.
        accepted_net = np.array([net.n_synapses for net in steps], dtype=float)
        accepted_inputs = np.array([net.live_structure()[0] for net in steps], dtype=float)
        logged = {
            "accepted net synapses": accepted_net,
            "accepted net input neurons": accepted_inputs,
        }
        # synapse counts span orders of magnitude (thousands to a few): plotted as log10
        send_series(rec, "pruning/synapses/accepted_net", ps, steps_idx, np.log10(accepted_net))
        send_series(rec, "pruning/neurons/accepted_net", ps, steps_idx, np.log10(accepted_inputs))
        series = {
            "synapses/synapses_left": "synapses left",
            "neurons/input_neurons_left": "input neurons left",
            "accuracy/after_pruning": "accuracy after pruning",
            "accuracy/validation": "validation accuracy",
            "accuracy/test": "test accuracy",
        }
        values: dict[str, np.ndarray] = {}
        for entity, col in series.items():
            if col not in hist.columns:
                continue
            vals = hist[col].astype("Float64").to_numpy(dtype=float, na_value=np.nan)
            values[entity] = vals
            ok = np.isfinite(vals)
            if ok.any():
                counts = entity.startswith(("synapses/", "neurons/"))
                plotted = np.log10(vals[ok]) if counts else vals[ok]
                send_series(rec, f"pruning/{entity}", ps, steps_idx[ok], plotted)
                logged[col] = vals
        if "retrained" in hist.columns:
            logged["retrained"] = (
                hist["retrained"].astype("Float64").to_numpy(dtype=float, na_value=np.nan)
            )
        accepted = np.array([s == "accepted" for s in status])
        rejected = np.array([s == "rejected" for s in status])
        val = values.get("accuracy/validation")
        if val is not None:
            # the accepted network's validation accuracy: the last accepted row's, carried on
            kept, cur = np.empty(len(val)), val[0]
            for k, v in enumerate(val):
                cur = v if (k == 0 or accepted[k] or status[k] == "") else cur
                kept[k] = cur
            send_series(rec, "pruning/accuracy/accepted_net", ps, steps_idx, kept)
            logged["accepted net validation accuracy"] = kept
            for name, mask in (("accepted_step", accepted), ("rejected_step", rejected)):
                if mask.any():
                    send_series(rec, f"pruning/accuracy/{name}", ps, steps_idx[mask], val[mask])
        left = values.get("synapses/synapses_left")
        if left is not None and rejected.any():
            send_series(
                rec,
                "pruning/synapses/rejected_step",
                ps,
                steps_idx[rejected],
                np.log10(left[rejected]),
            )
        logged["status"] = status

        def lines(name, colour=None):
            return rr.SeriesLines(names=name, colors=colour).visualizer()

        def points(name, colour, marker="circle", size=4.0):
            return rr.SeriesPoints(
                names=name, colors=colour, markers=marker, marker_sizes=size
            ).visualizer()

        shares = stack_shares([3, 2, 5])
        height = [view_height_px((k, sum(shares))) for k in shares]
        axis_x = sequence_axis(len(hist) - 1)
        rejected_marker = points("rejected step", REJECTED_RGB8, "cross", 7.0)
        syn_view = series_view(
            "pruning/synapses",
            "synapses left",
            LOG_COUNT_UNIT,
            values=[np.log10(accepted_net)] + ([np.log10(left)] if left is not None else []),
            n_entries=3,
            height_px=height[0],
            axis_x=axis_x,
            overrides={
                "/pruning/synapses/accepted_net": lines(
                    "accepted network (drawn)", PALETTE_RGB8[0]
                ),
                "/pruning/synapses/synapses_left": points("candidate (Table 5.2)", GREY_RGB8),
                "/pruning/synapses/rejected_step": rejected_marker,
            },
        )
        inputs = values.get("neurons/input_neurons_left")
        neuron_view = series_view(
            "pruning/neurons",
            "input neurons left",
            LOG_COUNT_UNIT,
            values=[np.log10(accepted_inputs)] + ([np.log10(inputs)] if inputs is not None else []),
            n_entries=2,
            height_px=height[1],
            axis_x=axis_x,
            overrides={
                "/pruning/neurons/accepted_net": lines("accepted network (drawn)", PALETTE_RGB8[0]),
                "/pruning/neurons/input_neurons_left": points("candidate", GREY_RGB8),
            },
        )
        acc_values = [v for k, v in values.items() if k.startswith("accuracy/")]
        acc_view = series_view(
            "pruning/accuracy",
            "accuracy",
            ACCURACY_UNIT,
            values=acc_values or None,
            n_entries=5,
            height_px=height[2],
            axis_x=axis_x,
            corner="RightBottom",
            # the candidates' validation accuracy is drawn as the accepted / rejected markers
            contents=["+ $origin/**", "- /pruning/accuracy/validation"],
            overrides={
                "/pruning/accuracy/accepted_net": lines(
                    "validation, accepted network", PALETTE_RGB8[0]
                ),
                "/pruning/accuracy/accepted_step": points(
                    "accepted step (validation)", ACCEPTED_RGB8, "circle", 6.0
                ),
                "/pruning/accuracy/rejected_step": points(
                    "rejected step (validation)", REJECTED_RGB8, "cross", 7.0
                ),
                "/pruning/accuracy/after_pruning": points(
                    "candidate before retraining", GREY_RGB8, "diamond", 3.0
                ),
                "/pruning/accuracy/test": points("test, candidate", PALETTE_RGB8[4], "square", 3.0),
            },
        )
        rec.send_blueprint(
            blueprint(
                rrb.Horizontal(
                    rrb.Vertical(
                        fixed_view_2d(
                            "network", "network accepted after the step", *NETWORK_BOUNDS
                        ),
                        rrb.TextDocumentView(origin="pruning/steps", name="steps, latest first"),
                        row_shares=[3, 2],
                    ),
                    rrb.Vertical(syn_view, neuron_view, acc_view, row_shares=shares),
                ),
                timeline="pruning_step",
            )
        )
    return pd.DataFrame(logged, index=pd.Index(steps_idx, name="pruning_step"))
