# Two commands for a reader: `make figures` (main job, full thesis scale) and `make test`;
# `make lab` opens the notebooks in JupyterLab.
# Every target depends on the environment stamp, so a fresh clone needs nothing else. pip and uv
# read their own configuration (PIP_INDEX_URL, UV_INDEX_URL, uv.toml): a company mirror works.
# MNIST is read from $THESIS_MNIST_DIR, else data/mnist/ (`make figures` downloads it there). A
# checkout that has the project's shared folder beside it (as CI's has) uses its copy when
# data/mnist/ lacks the files.
SHELL := /bin/bash
PYTHON ?= python3.11
SCALE ?= full
VENV := .venv
PY := $(VENV)/bin/python
UV := $(VENV)/bin/uv
UV_VERSION := 0.13.14
STAMP := $(VENV)/.stamp
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.py))
ifeq ($(origin THESIS_MNIST_DIR),undefined)
ifeq ($(wildcard data/mnist/train-images-idx3-ubyte.gz),)
ifneq ($(wildcard ../shared/data/mnist/train-images-idx3-ubyte.gz),)
export THESIS_MNIST_DIR := $(abspath ../shared/data/mnist)
endif
endif
endif
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: setup test lint figures lab data recordings bench lock clean

setup: $(STAMP)

$(STAMP): environment.lock pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python 3.11 is required)"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check "uv==$(UV_VERSION)"
	$(UV) pip sync --quiet --python $(PY) --require-hashes environment.lock
	$(UV) pip install --quiet --python $(PY) --no-deps -e .
	$(PY) -m ipykernel install --sys-prefix --name python3 --display-name "Python 3" >/dev/null
	touch $(STAMP)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# every core: one pytest-xdist worker per core; an idle worker takes queued tests from a busy one
test: lint
	SCALE=quick $(PY) -m pytest -q -n auto --dist worksteal

# JOBS: notebooks side by side (default: the cores); the report: build/report/index.html;
# at full scale the README's generated results tables are then written from figures/
figures: $(STAMP)
	$(PY) -m thesislib.xor_mnist --download
	SCALE=$(SCALE) $(PY) -m thesislib.runner $(NOTEBOOKS) $(if $(JOBS),--jobs $(JOBS))
	$(if $(filter full,$(SCALE)),$(PY) -m thesislib.runner.readme)

# JupyterLab on the notebooks (PORT, default 8888; a busy port: the next free one)
lab: $(STAMP)
	$(PY) -m thesislib.lab $(if $(PORT),--port $(PORT))

data: $(STAMP)
	SCALE=$(SCALE) $(PY) -m thesislib.sim
	SCALE=$(SCALE) $(PY) -m thesislib.features

recordings: $(STAMP)
	SCALE=$(SCALE) $(PY) -m thesislib.viz.recording

bench: $(STAMP)
	@fail=0; for b in bench/*.py; do echo "== $$b"; $(PY) $$b || { echo "!! $$b missed a target"; fail=1; }; done; exit $$fail

lock: $(STAMP)
	$(UV) pip compile pyproject.toml --extra test --generate-hashes --python-version 3.11 \
		-o environment.lock

clean:
	rm -rf build .pytest_cache .ruff_cache
	find data -mindepth 1 ! -name README.md -exec rm -rf {} +
