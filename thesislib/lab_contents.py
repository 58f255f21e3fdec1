"""The contents manager of ``make lab``: jupytext's, giving each notebook the kernel's
``language_info`` when it is read (:mod:`thesislib.lab` says why)."""

from __future__ import annotations

import jupytext

from .lab import kernel_language_info

__all__ = ["LabContentsManager"]


class LabContentsManager(jupytext.TextFileContentsManager):
    """jupytext's contents manager; every notebook it reads for the ``python3`` kernel gets
    that kernel's ``language_info`` (kept out of a ``.py`` when saved, as jupytext does), so
    JupyterLab does not mark it changed when the kernel starts."""

    def get(self, path, content=True, type=None, format=None, **kwargs):
        model = super().get(path, content=content, type=type, format=format, **kwargs)
        if content and model.get("type") == "notebook" and model.get("content") is not None:
            meta = model["content"].setdefault("metadata", {})
            if meta.get("kernelspec", {}).get("name", "python3") == "python3":
                meta.setdefault("language_info", kernel_language_info())
        return model
