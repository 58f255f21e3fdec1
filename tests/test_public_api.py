"""The top-level public face: every name other code relies on, cheap to import, signatures kept."""

import inspect
import subprocess
import sys

import pytest

import thesislib

RELIED_ON = [
    "simulate",
    "load_sweep",
    "generate_sweep",
    "RunOptions",
    "feature_vectors",
    "build_dataset",
    "FeedForwardNetwork",
    "KittClassifier",
    "prune",
    "load_mnist",
    "make_xor",
    "record_gait",
    "TERRAIN_NAMES",
    "similarity_matrix",
]


def test_import_is_cheap_and_loads_no_mujoco():
    code = (
        "import sys, thesislib\n"
        "heavy = [m for m in ('mujoco', 'matplotlib', 'sklearn', 'pandas', 'rerun') if m in sys.modules]\n"
        "print(heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("name", RELIED_ON)
def test_public_name_resolves(name):
    assert name in thesislib.__all__ and name in dir(thesislib)
    assert getattr(thesislib, name) is not None


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        thesislib.nope  # noqa: B018


def _params(f):
    return list(inspect.signature(f).parameters)


def test_signatures_relied_on():
    assert _params(thesislib.simulate)[:4] == ["terrain", "n_runs", "terrain_noise", "seed"]
    assert _params(thesislib.feature_vectors)[:3] == ["values", "timesteps", "sensors"]
    assert _params(thesislib.prune)[:8] == [
        "network",
        "X_train",
        "y_train",
        "X_val",
        "y_val",
        "required_accuracy",
        "levels",
        "criterion",
    ]
    assert "seed" in _params(thesislib.make_xor)
    assert _params(thesislib.build_dataset)[0] == "name"
    assert len(thesislib.TERRAIN_NAMES) == 14
