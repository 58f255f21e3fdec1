"""Execute the project's notebooks headless with nbclient, side by side as their needs allow.

Notebooks are committed as jupytext *percent* scripts (``notebooks/NN_name.py``): plain Python
with ``# %%`` cell markers, so diffs stay readable and no stale output is ever committed.
:func:`run_notebook` executes one with nbclient in its folder, with a timeout per cell, and
writes the executed copy to ``build/notebooks/NN_name.ipynb``; a failing cell, a cell past its
timeout and a dead kernel are each reported with the cell's number and source.

The command line plans before it runs. Each notebook declares what it needs in its jupytext
header (``thesis: needs: [...]``, :mod:`.needs`): *stages* (the sweep, the datasets, MNIST, the
realistic runs: expensive caches several notebooks read) and other notebooks (whose tables it
reads). An unknown need, a needed notebook neither given nor up to date, and a cycle are errors
before anything runs. Stages run first, once; then notebooks run side by side, up to ``--jobs``
at a time (default: the cores), each as soon as what it needs is done (:mod:`.schedule`).

Why side by side and not only "stages up front on all cores": most of the time goes to
notebooks that need no stage or only MNIST (network verification, pruning, the online and gait
studies) and to single-threaded parts of notebooks (tables, figures, pruning loops). Running
independent notebooks beside each other fills the second core with those, while the stages and
the long parallel maps inside notebooks (terrain evaluations, pruning seeds) still use every
core through the one executor. Both share one core pool (:mod:`thesislib.cores`): the runner
holds a core for each running job and the executors take the free ones, so the machine stays
busy without running more processes than cores.

A notebook is skipped, as ``make`` would, when its source, the library's source, the scale, the
``THESIS_*`` folders and the notebooks it needs are what they were at its last successful run,
and the outputs it wrote then are all there with the same content; ``--force`` runs it anyway.
Outputs are known because every figure, table and recording writer logs what it writes to a
file the runner names for each notebook (:mod:`thesislib.outputs`): that stays right when
notebooks run side by side. The record of a run is ``build/notebooks/NN_name.run.json``.

Each job's wall and CPU time is printed when it ends and summarised at the end, and written to
``build/notebooks/timings.json`` (``scale``, ``cores``, ``jobs``, ``total_s``, ``cpu_s``,
``date``, ``commit``, ``notebooks`` with each one's ``wall_s`` and ``cpu_s``, ``stages``); then
``build/report/index.html`` is written (:mod:`.report`). The outputs are the same, byte for byte,
whatever ``--jobs`` (``tests/test_runner_parallel.py``), apart from the tables and figures that
show measured times.

Command line::

    python -m thesislib.runner notebooks/*.py [--jobs N] [--timeout 3600] [--force] [--out DIR]
"""

from .cli import main
from .execute import NotebookError, RunResult, run_key, run_notebook, up_to_date
from .timings import timings_path

__all__ = ["NotebookError", "RunResult", "run_notebook", "run_key", "up_to_date", "main",
           "timings_path"]  # fmt: skip
