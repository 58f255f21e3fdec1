"""What an executed notebook holds for its reader: finished progress bars, and its warnings.

nbclient keeps a tqdm bar (``tqdm.auto`` in a kernel with ipywidgets) as a widget view whose
plain-text fallback is the bar's first state (``0%|          | 0/2``), plus the widgets' final
state in the notebook's metadata. Opened in JupyterLab or exported to HTML, that reads as a
run that never moved, or needs ``@jupyter-widgets/html-manager`` from a CDN to draw the bar.
:func:`finish_progress_bars` replaces each bar by its final text, composed from the stored
state as tqdm's own text bar would print it (``work: 100%|██████████| 3/3 [00:01<00:00, ...]``),
drops the bars that closed themselves (``leave=False``) and then the widget state, so the
executed copy needs no widget manager and nothing from the network.

:func:`output_warnings` lists the warnings a notebook's outputs show (Python's
``...Warning:`` lines and numpy's ``RuntimeWarning`` text on stderr), cell by cell, so the
report and the tests can find a warning that no text explains.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

__all__ = [
    "finish_progress_bars",
    "output_warnings",
    "OutputWarning",
    "WIDGET_VIEW",
    "WIDGET_STATE",
]

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
_BAR_WIDTH = 10  # tqdm's text bar width in a notebook's fallback text
_WARNING = re.compile(r"^(?:.*?:\d+: )?(\w*Warning): (.*)$", re.M)


def _state(nb) -> dict:
    widgets = nb.get("metadata", {}).get("widgets", {}) or {}
    return (widgets.get(WIDGET_STATE) or {}).get("state", {}) or {}


def _ref(value) -> str:
    return value.removeprefix("IPY_MODEL_") if isinstance(value, str) else ""


def _text(value) -> str:
    return html.unescape(str(value or "")).replace("\u2007", " ")


def _bar_text(model_id: str, state: dict) -> str | None:
    """The final text of a tqdm bar (an ``HBox`` of ``HTML``, ``FloatProgress``, ``HTML``), or
    ``None`` when the view is no tqdm bar; ``""`` when the bar hid itself when it closed."""
    box = state.get(model_id)
    if not box or box.get("model_name") != "HBoxModel":
        return None
    children = [state.get(_ref(c)) for c in box.get("state", {}).get("children", [])]
    kinds = [c.get("model_name") if c else None for c in children]
    if kinds != ["HTMLModel", "FloatProgressModel", "HTMLModel"]:
        return None
    layout = state.get(_ref(box["state"].get("layout")), {}).get("state", {})
    if layout.get("visibility") == "hidden" or layout.get("display") == "none":
        return ""
    left, bar, right = (c["state"] for c in children)
    lo, hi, value = (float(bar.get(k) or 0.0) for k in ("min", "max", "value"))
    frac = 0.0 if hi <= lo else min(max((value - lo) / (hi - lo), 0.0), 1.0)
    full = int(round(frac * _BAR_WIDTH))
    blocks = "█" * full + " " * (_BAR_WIDTH - full)
    text = f"{_text(left.get('value')).rstrip()}|{blocks}|{_text(right.get('value'))}"
    if bar.get("bar_style") == "danger":
        text += "  (stopped by an error)"
    return text


def _display(text: str):
    import nbformat

    return nbformat.from_dict({"output_type": "display_data", "metadata": {},
                               "data": {"text/plain": text}})  # fmt: skip


def finish_progress_bars(nb) -> int:
    """Replace every tqdm widget output of ``nb`` (an nbformat notebook, changed in place) by
    its final text (a ``text/plain`` display); remove the bars that hid themselves on closing
    and, when no widget view is left, the widget state. Returns the number of bars replaced
    or removed. Other widgets are left as they are."""
    state = _state(nb)
    done = 0
    left_views = False
    for cell in nb.get("cells", []):
        outputs = cell.get("outputs")
        if not outputs:
            continue
        kept = []
        for out in outputs:
            view = (out.get("data") or {}).get(WIDGET_VIEW)
            if view is None:
                kept.append(out)
                continue
            text = _bar_text(str(view.get("model_id", "")), state)
            if text is None:
                kept.append(out)
                left_views = True
                continue
            done += 1
            if text:
                kept.append(_display(text))
        cell["outputs"] = kept
    if not left_views:
        nb.get("metadata", {}).pop("widgets", None)
    return done


@dataclass(frozen=True)
class OutputWarning:
    """A warning shown in an executed notebook's output: the cell's index, the warning's
    category (``ConvergenceWarning``) and its message."""

    cell: int
    category: str
    message: str


def _output_text(out) -> str:
    if out.get("output_type") == "stream":
        return out.get("name") == "stderr" and "".join(out.get("text", "")) or ""
    return ""


def output_warnings(nb) -> list[OutputWarning]:
    """The warnings ``nb``'s outputs show (stderr text with a ``...Warning: message`` line),
    one per line, in cell order."""
    found = []
    for i, cell in enumerate(nb.get("cells", [])):
        for out in cell.get("outputs", []) or []:
            for m in _WARNING.finditer(_output_text(out)):
                found.append(OutputWarning(i, m.group(1), m.group(2).strip()))
    return found
