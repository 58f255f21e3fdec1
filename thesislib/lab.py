"""``make lab`` (``python -m thesislib.lab``): JupyterLab on the notebooks, for readers.

JupyterLab is started in the repository with jupytext's contents manager, so the percent
scripts ``notebooks/NN_name.py`` open as notebooks (double-click: JupyterLab's default viewer
for Python files is set to jupytext's notebook in this environment's settings), and the executed
copies ``build/notebooks/NN_name.ipynb`` (written by ``make figures``) open with their outputs.
The kernel is this environment's (``.venv``'s ``python3``, found first on ``JUPYTER_PATH``), so
``import thesislib`` works in every notebook. Progress bars render as widgets (ipywidgets).

A notebook opens unmodified. JupyterLab marks a notebook changed as soon as its kernel
reports a ``language_info`` or a kernel display name other than the notebook's: the percent
scripts carry no ``language_info`` (jupytext leaves it out of the ``.py``), and the executed
copies name the kernel as the runner does. So the server's contents manager
(:class:`thesislib.lab_contents.LabContentsManager`, jupytext's with one addition) gives every notebook it reads the
``language_info`` this environment's kernel reports (nothing of it is written back into a
``.py``), and :func:`lab_environment` keeps the kernel's display name the one the notebooks
carry (:data:`KERNEL_DISPLAY_NAME`).

The port: ``--port`` (default 8888); when it is taken, the next free one is used and both are
said. The server listens on 127.0.0.1 only, with Jupyter's token.

    python -m thesislib.lab [--port 8888] [--no-browser]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

from .config import ROOT

__all__ = [
    "port_free",
    "pick_port",
    "lab_environment",
    "lab_command",
    "main",
    "kernel_language_info",
    "KERNEL_DISPLAY_NAME",
]

CONTENTS_MANAGER = "thesislib.lab_contents.LabContentsManager"
KERNEL_DISPLAY_NAME = "Python 3"
"""The kernel's name as the notebooks' headers and the runner's executed copies carry it."""
_DOCMANAGER = "@jupyterlab/docmanager-extension:plugin"
_OVERRIDES = {_DOCMANAGER: {"defaultViewers": {"python": "Jupytext Notebook"}}}


def port_free(port: int, host: str = "127.0.0.1") -> bool:
    """True when nothing listens on ``host:port`` and it can be bound."""
    with socket.socket() as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def pick_port(port: int, tries: int = 50) -> int:
    """``port`` if free, else the next free one above it.

    Raises
    ------
    ValueError
        ``port`` is not in 1-65535.
    OSError
        No free port among ``port`` .. ``port + tries - 1`` (the message names them).
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ValueError(f"port must be an integer in 1-65535, got {port!r}")
    for p in range(port, min(port + tries, 65536)):
        if port_free(p):
            return p
    raise OSError(f"ports {port}-{port + tries - 1} are all busy: free one or pass --port")


def kernel_language_info() -> dict:
    """The ``language_info`` this environment's ``python3`` kernel reports (ipykernel's)."""
    from ipykernel.ipkernel import IPythonKernel

    return json.loads(json.dumps(IPythonKernel.language_info))


def _kernel_display_name(share: Path) -> None:
    """This environment's python3 kernelspec named :data:`KERNEL_DISPLAY_NAME` (``make setup``
    installs it so; an older environment's ``Python 3 (ipykernel)`` is renamed)."""
    spec = share / "kernels" / "python3" / "kernel.json"
    try:
        doc = json.loads(spec.read_text())
    except (OSError, ValueError):
        return
    if doc.get("display_name") != KERNEL_DISPLAY_NAME:
        doc["display_name"] = KERNEL_DISPLAY_NAME
        try:
            spec.write_text(json.dumps(doc, indent=1) + "\n")
        except OSError:
            pass


def lab_environment() -> dict[str, str]:
    """The environment of the server: this ``.venv``'s Jupyter data first (its python3 kernel,
    its JupyterLab settings), and JupyterLab's default viewer for ``.py`` set to jupytext's."""
    share = Path(sys.prefix) / "share" / "jupyter"
    settings = share / "lab" / "settings"
    settings.mkdir(parents=True, exist_ok=True)
    path = settings / "overrides.json"
    try:
        current = json.loads(path.read_text())
    except (OSError, ValueError):
        current = {}
    if current.get(_DOCMANAGER) != _OVERRIDES[_DOCMANAGER]:
        path.write_text(json.dumps({**current, **_OVERRIDES}, indent=2) + "\n")
    _kernel_display_name(share)
    env = dict(os.environ)
    env["JUPYTER_PATH"] = os.pathsep.join(
        [str(share), *filter(None, env.get("JUPYTER_PATH", "").split(os.pathsep))]
    )
    return env


def lab_command(port: int, *, browser: bool = True, app: str = "lab", extra=()) -> list[str]:
    """The command line of the server on ``port`` (``app``: ``lab``, or ``server`` headless)."""
    cmd = [
        sys.executable, "-m", "jupyter", app,
        f"--ServerApp.root_dir={ROOT}",
        f"--ServerApp.contents_manager_class={CONTENTS_MANAGER}",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
    ]  # fmt: skip
    if app == "lab":
        cmd.append("--LabApp.default_url=/lab/tree/notebooks")
    if not browser:
        cmd.append("--no-browser")
    if hasattr(os, "geteuid") and os.geteuid() == 0:  # containers and CI run as root
        cmd.append("--allow-root")
    return cmd + list(extra)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m thesislib.lab", description=__doc__)
    parser.add_argument("--port", type=int, default=8888, help="default 8888")
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser")
    args = parser.parse_args(argv)
    try:
        port = pick_port(args.port)
    except (ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if port != args.port:
        print(f"lab: port {args.port} is busy (another program listens on it); using {port}")
    print(
        f"lab: JupyterLab on http://127.0.0.1:{port}/lab/tree/notebooks (the URL with its token "
        "follows); the percent scripts open as notebooks, build/notebooks/*.ipynb with outputs"
    )
    cmd = lab_command(port, browser=not args.no_browser)
    try:
        return subprocess.call(cmd, env=lab_environment())
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
