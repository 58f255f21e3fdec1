"""Test-session settings: each test process is one core.

``make test`` runs the suite on every core with pytest-xdist (``-n auto``): each xdist worker
is one process, so the executors inside it run their tasks in that process
(``THESIS_CORES=1``, :func:`thesislib.cores.cores`) and simulations use one rollout thread
(results do not depend on either). Tests of the parallel paths set their own values. Caches
under ``data/`` are shared by the workers: the store serialises writers of one entry with a
lock and the sweep locks each chunk, so two workers that need the same entry compute it once.
"""

import os
from html.parser import HTMLParser
from pathlib import Path

import pytest

os.environ.setdefault("THESIS_CORES", "1")
os.environ.setdefault("THESIS_SIM_THREADS", "1")


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k == "id" and v:
                self.ids.add(v)
            if k in ("href", "src") and v:
                self.links.append((tag, k, v))


def _check_links(index: Path) -> list[Path]:
    """Every link of the report resolves: files exist, anchors exist, nothing loads from the
    network. Returns the pages visited."""
    from urllib.parse import unquote

    seen, todo = [], [index]
    while todo:
        page = todo.pop()
        if page in seen:
            continue
        seen.append(page)
        parser = _Links()
        parser.feed(page.read_text())
        for tag, attr, link in parser.links:
            if link.startswith("data:"):
                continue
            if link.startswith(("http://", "https://")):
                assert attr == "href" and tag == "a", f"{page.name} loads {link} from the network"
                continue
            target, _, anchor = link.partition("#")
            path = (page.parent / unquote(target)).resolve() if target else page
            assert path.is_file(), f"{page.name}: {link} does not resolve"
            if anchor and path.suffix == ".html":
                ids = _Links()
                ids.feed(path.read_text())
                # as browsers look it up: the fragment as written, then percent-decoded
                found = anchor in ids.ids or unquote(anchor) in ids.ids
                assert found, f"{page.name}: anchor {link} is missing"
            if path.suffix == ".html":
                todo.append(path)
    return seen


def pytest_collection_modifyitems(config, items):
    """The whole-pipeline test first: under pytest-xdist it then runs beside the other tests
    instead of after them (it takes longest)."""
    items.sort(key=lambda item: not item.nodeid.startswith("tests/test_pipeline.py"))


@pytest.fixture
def check_links():
    """``check_links(index)``: assert that every link of the HTML report at ``index``
    resolves; returns the pages visited."""
    return _check_links


def _obey_file_modes():
    """Drop root's overrides of file modes (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER)
    from this process's bounding set: a child started with it as ``preexec_fn`` cannot write a
    read-only folder even as root."""
    import ctypes

    if os.geteuid() != 0:
        return
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2, 3):
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


@pytest.fixture
def obey_file_modes():
    """``preexec_fn`` for a child process that obeys file modes even as root (tests of
    read-only folders)."""
    return _obey_file_modes
