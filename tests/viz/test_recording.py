import numpy as np
import pytest

from thesislib.nn import FeedForwardNetwork
from thesislib.viz.recording import logged, network_lines, read_rrd, record_gait, record_training
from thesislib.xor_mnist import make_xor


def _scalar(df):
    return np.array([v[0] for v in df["Scalars:scalars"]])


def test_training_recording_round_trip(tmp_path):
    X, y = make_xor(0)
    net = FeedForwardNetwork([2, 6, 1], seed=1)
    path = tmp_path / "train.rrd"
    df = record_training(net, X[:400], y[:400], path, epochs=4, learning_rate=0.5, seed=3)
    assert path.is_file() and not (tmp_path / "train.rrd.tmp").exists()
    rec = read_rrd(path)
    for col in ("train_accuracy", "val_accuracy", "train_error", "val_error"):
        group = "accuracy" if col.endswith("accuracy") else "error"
        series = rec[f"/metrics/{group}/{col}"]
        assert list(series["epoch"]) == list(range(5))
        np.testing.assert_array_equal(_scalar(series), df[col].to_numpy())
    assert len(rec["/network/synapses"]) == 5 and len(rec["/xor/regions"]) == 5
    # the last drawing is the trained network: one line per live synapse
    strips = rec["/network/synapses"]["LineStrips2D:strips"].iloc[-1]
    assert len(strips) == net.n_synapses == 18
    # the logged accuracy equals the network's own after training
    assert df["train_accuracy"].iloc[-1] == net.accuracy(X[:400], y[:400])


def test_network_lines_follow_masks():
    net = FeedForwardNetwork([3, 4, 2], seed=0)
    mask = np.zeros((3, 4), dtype=bool)
    mask[0, :] = True  # input 0 loses every synapse
    net.remove_synapses(0, mask)
    strips, colours, radii, points, _ = network_lines(net)
    assert len(strips) == net.n_synapses == 8 + 8
    assert len(points) == 2 + 4 + 2  # the dead input is not drawn
    w = net.weights[1].ravel()
    # colour encodes the sign: red for positive, blue for negative (last 8 lines: layer 1)
    assert np.all((colours[-8:, 0] > colours[-8:, 2]) == (w >= 0))
    assert radii.max() == pytest.approx(0.04)


def test_read_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="recording not found"):
        read_rrd(tmp_path / "none.rrd")


def test_gait_recording_equals_simulation(tmp_path):
    from thesislib.sim import SENSOR_NAMES, simulate

    path = tmp_path / "gait_ice.rrd"
    values = record_gait("ice", path, seed=1)
    stored = simulate("ice", 1, 0.0, seed=1).values[0]
    np.testing.assert_array_equal(values, stored)  # recording does not change the run
    rec = read_rrd(path)
    times = None
    for j, name in enumerate(SENSOR_NAMES):
        group = "foot_contact" if name.startswith("F") else None
        matches = [k for k in rec if k.endswith(f"/{name}") and k.startswith("/sensors/")]
        assert len(matches) == 1, name
        if group:
            assert matches[0] == f"/sensors/foot_contact/{name}"
        series = rec[matches[0]]
        assert len(series) == 100
        np.testing.assert_array_equal(_scalar(series), values[:, j].astype(float))
        t = series["sim_time"].to_numpy()
        times = t if times is None else times
        np.testing.assert_array_equal(t, times)  # all series share the 10 Hz rows
    assert times[0] == 100_000_000 and np.all(np.diff(times) == 100_000_000)
    assert len(rec["/cpg/o1"]) == 100 and len(rec["/cpg/o2"]) == 100
    trunk = rec["/world/robot/trunk"]
    assert len(trunk) == 1000  # a pose after every physics step
    assert set(trunk["sim_time"].to_numpy()[9::10]) >= set(times)  # joins the sensor rows
    info = rec["/run/info"]["TextDocument:text"].iloc[0][0]
    assert "terrain: ice" in info and "seed: 1" in info
    assert "/world/terrain" in rec


def test_gait_recording_bad_terrain(tmp_path):
    with pytest.raises(ValueError, match="unknown terrain 'lava'"):
        record_gait("lava", tmp_path / "x.rrd")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_pruning_recording_round_trip(tmp_path):
    from thesislib.pruning import XOR_PROTOCOL, prune
    from thesislib.viz.recording import logged, record_pruning
    from thesislib.xor_mnist import train_val_test_split

    X, y = make_xor(2)
    X_tr, y_tr, X_va, y_va, X_te, y_te = train_val_test_split(X, y, seed=2)
    kw = XOR_PROTOCOL.prune_kwargs(levels=(50, 20))
    steps = []
    result = prune(
        XOR_PROTOCOL.network(seed=2),
        X_tr, y_tr, X_va, y_va,
        X_test=X_te, y_test=y_te, seed=2,
        callback=lambda step, net, row: steps.append(net.copy()),
        **kw,
    )  # fmt: skip
    path = tmp_path / "prune.rrd"
    df = record_pruning(steps, result.history, path)
    rec = read_rrd(path)
    n = len(result.history)
    left = rec["/pruning/synapses/synapses_left"]
    assert list(left["pruning_step"]) == list(range(n))
    np.testing.assert_allclose(  # plotted as log10 of the count
        10 ** logged(left, "Scalars:scalars"), result.history["synapses left"], rtol=1e-9
    )
    drawn = rec["/network/synapses"]["LineStrips2D:strips"]
    assert [len(s) for s in drawn] == [net.n_synapses for net in steps]
    assert steps[-1].n_synapses == result.network.n_synapses  # the last drawing is the minimum
    np.testing.assert_array_equal(df["accepted net synapses"], [s.n_synapses for s in steps])
    # every step is in the text log, the rejected ones marked (the loop ends on a rejection)
    assert list(rec["/pruning/log"]["pruning_step"]) == list(range(n))
    rejected = result.history.index[result.history["retrained"] == False].tolist()  # noqa: E712
    assert rejected and rejected[-1] == n - 1
    assert list(rec["/pruning/accuracy/rejected_step"]["pruning_step"]) == rejected
    texts = [t[0] for t in rec["/pruning/log"]["TextLog:text"]]
    assert all(("REJECTED" in texts[k]) == (k in rejected) for k in range(n))
    inputs = rec["/pruning/neurons/input_neurons_left"]
    np.testing.assert_allclose(_scalar(inputs), np.log10(result.history["input neurons left"]))
    with pytest.raises(ValueError, match="networks for"):
        record_pruning(steps[:-1], result.history, tmp_path / "bad.rrd")


# --------------------------------------------------------------------------- atomic writes (issue 11)
def _dead_pid() -> int:
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_two_gait_recordings_of_one_file_at_once_both_succeed(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from thesislib.sim import SENSOR_NAMES

    path = tmp_path / "gait_ice.rrd"
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(record_gait, "ice", path, seed=s) for s in (1, 2)]
        values = [f.result() for f in futures]  # neither call raises
    rec = read_rrd(path)  # one whole, readable recording: that of either call
    name = SENSOR_NAMES[0]
    (entity,) = [k for k in rec if k.startswith("/sensors/") and k.endswith(f"/{name}")]
    got = _scalar(rec[entity])
    info = rec["/run/info"]["TextDocument:text"].iloc[0][0]
    k = 0 if "seed: 1," in info else 1
    np.testing.assert_array_equal(got, values[k][:, 0].astype(float))
    assert len(rec["/world/robot/trunk"]) == 1000
    assert [p.name for p in tmp_path.iterdir()] == ["gait_ice.rrd"]  # no temporary left


def test_recording_into_a_folder_is_refused_without_litter(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    with pytest.raises(IsADirectoryError, match="sub: it is a folder; give a file name"):
        record_gait("ice", sub, seed=1)
    X, y = make_xor(0)
    with pytest.raises(IsADirectoryError, match="it is a folder"):
        record_training(FeedForwardNetwork([2, 2, 1]), X[:20], y[:20], sub, epochs=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]  # no sub.tmp
    assert not list(sub.iterdir())


def test_failed_recording_leaves_no_litter_and_keeps_the_old_file(tmp_path):
    X, y = make_xor(0)
    path = tmp_path / "train.rrd"
    record_training(FeedForwardNetwork([2, 3, 1], seed=1), X[:40], y[:40], path, epochs=1)
    before = path.read_bytes()
    bad_y = np.full(40, 7)  # not a class of a 1-output network: fit raises mid-recording
    with pytest.raises(ValueError, match="labels outside the classes"):
        record_training(FeedForwardNetwork([2, 3, 1], seed=1), X[:40], bad_y, path, epochs=1)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["train.rrd"]


def test_a_killed_recordings_temporary_file_is_removed_by_the_next_write(tmp_path):
    litter = tmp_path / f".tmp-{_dead_pid()}-0123abcd-train.rrd"
    litter.write_bytes(b"\0" * 1000)  # what a killed `save` leaves
    X, y = make_xor(0)
    record_training(FeedForwardNetwork([2, 2, 1]), X[:20], y[:20], tmp_path / "t.rrd", epochs=1)
    assert [p.name for p in tmp_path.iterdir()] == ["t.rrd"]


@pytest.mark.parametrize("run", [-1, 1.0, 1.5, True, "0"])
def test_gait_recording_bad_run_index(tmp_path, run):
    with pytest.raises(ValueError, match="run must be an integer >= 0"):
        record_gait("ice", tmp_path / "x.rrd", run=run)
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------- viewer layout (issue: web viewer)
def _first(df, col):
    """The first non-null value of a blueprint frame's column (properties come in several rows)."""
    for v in df[col] if col in df.columns else []:
        if v is not None and not (np.ndim(v) == 0 and v != v):
            return v
    return None


def _views(bp) -> dict:
    """``{view path: {"class", "name", "origin", <property>: frame}}`` of a blueprint."""
    views = {}
    for key, df in bp.items():
        parts = key.split("/")
        if len(parts) == 3 and parts[1] == "view":
            views.setdefault(key, {}).update(
                {
                    "class": _first(df, "ViewBlueprint:class_identifier")[0],
                    "name": _first(df, "ViewBlueprint:display_name")[0],
                    "origin": _first(df, "ViewBlueprint:space_origin")[0],
                }
            )
        elif len(parts) == 4 and parts[1] == "view":
            views.setdefault("/".join(parts[:3]), {})[parts[3]] = df
    return views


def _series_under(rec, origin: str, view=None) -> dict:
    """The series under ``origin`` (without those the view's query leaves out)."""
    out = {
        k: _gappy_scalar(v)
        for k, v in rec.items()
        if (k.startswith(f"/{origin}/") or k == f"/{origin}") and "Scalars:scalars" in v
    }
    if view is not None and "ViewContents" in view:
        query = [q.replace("$origin", f"/{origin}") for q in
                 _first(view["ViewContents"], "ViewContents:query")]  # fmt: skip
        query = [q if q[:2] in ("+ ", "- ") else f"+ {q}" for q in query]

        def match(entity, pattern):
            if pattern.endswith("/**"):
                return entity.startswith(pattern[:-2]) or entity == pattern[:-3]
            return entity == pattern

        out = {
            k: v
            for k, v in out.items()
            if any(match(k, q[2:]) for q in query if q[0] == "+")
            and not any(match(k, q[2:]) for q in query if q[0] == "-")
        }
    return out


def _gappy_scalar(df):
    """Scalars of a series with empty rows (clears): NaN there."""
    return np.array([v[0] if len(v) else np.nan for v in df["Scalars:scalars"]])


def _assert_legend_off_the_curves(rec, view):
    """The y range leaves the legend's corner free: all data below (top corner) or above
    (bottom corner) the share of the axis a legend of that many lines needs (5 % each). A plot
    of one series may hide its legend (its title names the series)."""
    series = _series_under(rec, view["origin"], view)
    assert series, view["name"]
    legend = view["PlotLegend"]
    if not bool(_first(legend, "PlotLegend:visible")[0]):
        assert len(series) == 1, f"{view['name']}: several series and no legend"
        return
    corner = int(_first(legend, "PlotLegend:corner")[0])  # 1 LeftTop 2 RightTop 3/4 ...Bottom
    assert "ScalarAxis" in view, f"{view['name']}: no y range, the legend covers the curves"
    lo, hi = _first(view["ScalarAxis"], "ScalarAxis:range")[0]
    data = np.concatenate(list(series.values()))
    data = data[np.isfinite(data)]
    need = 0.05 * len(series) * (hi - lo)
    if corner in (1, 2):
        assert data.max() <= hi - need and data.min() >= lo, view["name"]
    else:
        assert data.min() >= lo + need and data.max() <= hi, view["name"]


def _assert_shared_panels(bp, timeline):
    from thesislib.viz.recording.rrd import COLLAPSE_PANELS

    state = 2 if COLLAPSE_PANELS else 3  # PanelState: Collapsed 2, Expanded 3
    for panel in ("/blueprint_panel", "/selection_panel"):
        assert int(_first(bp[panel], "PanelBlueprint:state")[0]) == state, panel
    assert int(_first(bp["/time_panel"], "TimePanelBlueprint:state")[0]) == state
    assert _first(bp["/time_panel"], "TimePanelBlueprint:timeline")[0] == timeline


@pytest.fixture(scope="module")
def gait_ice(tmp_path_factory):
    path = tmp_path_factory.mktemp("gait") / "gait_ice.rrd"
    record_gait("ice", path, seed=1)
    return path


def test_gait_view_follows_the_trunk_with_solid_shapes(gait_ice):
    import rerun as rr

    from thesislib.viz.recording import read_blueprint

    rec, bp = read_rrd(gait_ice), read_blueprint(gait_ice)
    views = _views(bp)
    (view3d,) = [v for v in views.values() if v["class"] == "3D"]
    eye = view3d["EyeControls3D"]
    track = _first(eye, "EyeControls3D:tracking_entity")[0]
    assert track == "world/robot/trunk/trunk"
    assert "Boxes3D:half_sizes" in rec[f"/{track}"]  # it has a shape the viewer can follow
    start = logged(rec["/world/robot/trunk"], "Transform3D:translation")[0]
    np.testing.assert_allclose(_first(eye, "EyeControls3D:look_target")[0], start, atol=1e-6)
    pos = np.asarray(_first(eye, "EyeControls3D:position")[0])
    assert pos[2] > start[2]  # looking down onto the robot
    # every robot shape is filled, none a see-through wireframe
    shapes = {
        k: v
        for k, v in rec.items()
        if k.startswith("/world/robot/") and any(c.endswith(":fill_mode") for c in v.columns)
    }
    kinds = {
        c.split(":")[0] for v in shapes.values() for c in v.columns if c.endswith(":fill_mode")
    }
    assert kinds == {"Boxes3D", "Capsules3D", "Ellipsoids3D"} and len(shapes) == 31
    solid = rr.components.FillMode.Solid.value
    for k, v in shapes.items():
        (col,) = [c for c in v.columns if c.endswith(":fill_mode")]
        assert int(v[col].iloc[0][0]) == solid, k
    n_robot_geoms = sum(
        1 for k, v in rec.items() if k.startswith("/world/robot/") and k.count("/") == 4
    )
    assert n_robot_geoms == len(shapes)  # no shape without a fill mode


def test_gait_plots_name_units_and_keep_legends_off_the_curves(gait_ice):
    from thesislib.viz.recording import read_blueprint

    rec, bp = read_rrd(gait_ice), read_blueprint(gait_ice)
    series = {v["origin"]: v for v in _views(bp).values() if v["class"] == "TimeSeries"}
    assert set(series) == {
        "sensors/angles/thoraco_TC",
        "sensors/angles/coxa_CTr",
        "sensors/angles/femur_FTi",
        "sensors/foot_contact",
        "cpg",
    }
    for origin, view in series.items():
        unit = "lpzrobots units" if "angles" in origin else "0-1" if "foot" in origin else "-1..1"
        assert f"({unit}" in view["name"] or unit in view["name"], view["name"]
        _assert_legend_off_the_curves(rec, view)
    assert len(_series_under(rec, "sensors/foot_contact")) == 6
    # no column stacks more than three plots: each keeps the height of a 6-line legend
    for key, df in bp.items():
        if (
            key.startswith("/container/")
            and int(_first(df, "ContainerBlueprint:container_kind")[0]) == 3
        ):
            inside = [c for c in _first(df, "ContainerBlueprint:contents") if c.startswith("view/")]
            plots = [c for c in inside if series.get(_views(bp)[f"/{c}"]["origin"])]
            assert len(plots) <= 3, key
    _assert_shared_panels(bp, "sim_time")


def test_training_view_keeps_100_neurons_apart_and_shares_the_layout(tmp_path):
    from thesislib.viz.recording import read_blueprint
    from thesislib.viz.recording.network_views import NETWORK_BOUNDS

    X, y = make_xor(0)
    net = FeedForwardNetwork([2, 100, 1], seed=1)
    path = tmp_path / "train.rrd"
    record_training(net, X[:100], y[:100], path, epochs=1, learning_rate=0.5)
    rec, bp = read_rrd(path), read_blueprint(path)
    pts = logged(rec["/network/neurons"], "Points2D:positions", row=0)
    radii = np.asarray(rec["/network/neurons"]["Points2D:radii"].iloc[0])
    hidden = np.isclose(pts[:, 0], 5.0)
    assert hidden.sum() == 100
    gap = np.diff(np.sort(pts[hidden, 1])).min()
    assert 2 * radii[hidden].max() < 0.75 * gap  # dots, not a bar
    assert 2 * np.asarray(rec["/network/synapses"]["LineStrips2D:radii"].iloc[0]).max() < gap
    labels = list(rec["/network/layers"]["Points2D:labels"].iloc[0])
    assert labels == ["inputs: 2", "hidden 1: 100", "outputs: 1"]
    views = _views(bp)
    (network,) = [v for v in views.values() if v["origin"] == "network"]
    xr, yr = (
        _first(network["VisualBounds2D"], "VisualBounds2D:range")[0][k]
        for k in ("x_range", "y_range")
    )
    np.testing.assert_allclose([xr, yr], NETWORK_BOUNDS)
    assert xr[0] < pts[:, 0].min() and pts[:, 0].max() < xr[1]
    assert yr[0] < pts[:, 1].min() and pts[:, 1].max() < yr[1]
    plots = [v for v in views.values() if v["class"] == "TimeSeries"]
    assert {v["name"] for v in plots} == {
        "accuracy (fraction correct)",
        "error (mean SSE per sample, Eq 3.7)",
    }
    for view in plots:
        _assert_legend_off_the_curves(rec, view)
    _assert_legends_fit_in_pixels(rec, bp)
    _assert_shared_panels(bp, "epoch")


def _synthetic_pruning_run():
    """A [2, 6, 1] net pruned in three steps: accepted, rejected (input 0 would die), accepted."""
    from thesislib.pruning.history import history_frame, history_row

    def cut(net, layer, pairs):
        mask = np.zeros(net.weights[layer].shape, dtype=bool)
        for i, j in pairs:
            mask[i, j] = True
        return net.copy().remove_synapses(layer, mask)

    net = FeedForwardNetwork([2, 6, 1], seed=0)
    a = cut(net, 0, [(0, 0), (1, 0), (0, 1)])  # hidden neuron 0 dies
    b = cut(a, 0, [(0, j) for j in range(6)])  # input 0 dies: rejected
    c = cut(a, 1, [(5, 0)])
    rows = [
        history_row(0, 50, None, net, float("nan"), None, None, 0.98, 0.97, 0.0),
        history_row(1, 50, 3, a, 0.9, True, 2, 0.96, 0.95, 0.1),
        history_row(2, 50, 6, b, 0.55, False, 10, 0.6, 0.58, 0.1),
        history_row(3, 20, 1, c, 0.95, True, 0, 0.95, 0.94, 0.1),
    ]
    return [net, a.copy(), a.copy(), c], history_frame(rows)


def test_pruning_view_marks_accepted_and_rejected_steps(tmp_path):
    from thesislib.viz.recording import read_blueprint, record_pruning
    from thesislib.viz.recording.network_views import NETWORK_BOUNDS

    steps, history = _synthetic_pruning_run()
    path = tmp_path / "prune.rrd"
    df = record_pruning(steps, history, path)
    rec, bp = read_rrd(path), read_blueprint(path)
    assert list(df["status"]) == ["initial", "accepted", "rejected", "accepted"]
    # input neurons have their own plot, not the synapse axis
    assert not [k for k in rec if k.startswith("/pruning/synapses/") and "input" in k]
    inputs = rec["/pruning/neurons/input_neurons_left"]  # counts as log10, like the synapses
    np.testing.assert_allclose(_scalar(inputs), np.log10([2, 2, 1, 2]))
    np.testing.assert_allclose(_scalar(rec["/pruning/neurons/accepted_net"]), np.log10([2] * 4))
    # which steps were accepted / rejected, and the accepted network's accuracy (no dip)
    assert list(rec["/pruning/accuracy/rejected_step"]["pruning_step"]) == [2]
    assert list(rec["/pruning/accuracy/accepted_step"]["pruning_step"]) == [1, 3]
    assert list(rec["/pruning/synapses/rejected_step"]["pruning_step"]) == [2]
    np.testing.assert_allclose(
        _scalar(rec["/pruning/accuracy/accepted_net"]), [0.98, 0.96, 0.96, 0.95]
    )
    log = rec["/pruning/log"]
    assert list(log["pruning_step"]) == [0, 1, 2, 3]
    text = [t[0] for t in log["TextLog:text"]]
    assert [lv[0] for lv in log["TextLog:level"]] == ["INFO", "INFO", "WARN", "INFO"]
    assert "ACCEPTED" in text[1] and "network now [2, 5, 1], 15 synapses" in text[1]
    assert "REJECTED" in text[2] and "candidate [1, 5, 1]" in text[2]
    assert "network stays [2, 5, 1], 15 synapses" in text[2]
    assert "network now [2, 4, 1], 14 synapses" in text[3]
    structure = [t[0] for t in rec["/network/structure"]["TextDocument:text"]]
    assert structure == ["[2, 6, 1]", "[2, 5, 1]", "[2, 5, 1]", "[2, 4, 1]"]
    assert list(rec["/network/layers"]["Points2D:labels"].iloc[-1]) == [
        "inputs: 2",
        "hidden 1: 4/6",
        "outputs: 1",
    ]
    views = _views(bp)
    names = {v["origin"]: v["name"] for v in views.values()}
    assert names["pruning/synapses"] == "synapses left (log10 of the count)"
    assert names["pruning/neurons"] == "input neurons left (log10 of the count)"
    assert names["pruning/accuracy"] == "accuracy (fraction correct)"
    # the steps, newest first and wrapped (a text log cuts long lines at the panel's edge)
    assert {v["class"] for v in views.values() if v["origin"] == "pruning/steps"} == {
        "TextDocument"
    }
    docs = [t[0] for t in rec["/pruning/steps"]["TextDocument:text"]]
    assert (
        docs[-1].splitlines()[0] == f"- {text[3]}" and docs[-1].splitlines()[-1] == f"- {text[0]}"
    )
    _assert_stacked_time_axes_line_up(bp)
    (network,) = [v for v in views.values() if v["origin"] == "network"]
    rng = _first(network["VisualBounds2D"], "VisualBounds2D:range")[0]
    np.testing.assert_allclose([rng["x_range"], rng["y_range"]], NETWORK_BOUNDS)  # no re-zoom
    for view in views.values():
        if view.get("class") == "TimeSeries":
            _assert_legend_off_the_curves(rec, view)
    _assert_legends_fit_in_pixels(rec, bp)
    _assert_shared_panels(bp, "pruning_step")


def test_legend_room_keeps_the_corner_free():
    from thesislib.viz.recording.rrd import legend_room

    data = [np.array([0.2, 0.9]), np.array([0.5])]
    for corner in ("RightTop", "LeftTop"):
        lo, hi = legend_room(data, 6, corner)
        assert lo < 0.2 and 0.9 <= hi - 0.06 * 6 * (hi - lo)
    lo, hi = legend_room(data, 2, "RightBottom")
    assert 0.2 >= lo + 0.06 * 2 * (hi - lo) and hi > 0.9
    assert legend_room([np.array([np.nan, 3.0, 3.0])], 1)[0] < 3.0  # flat and NaN-safe


def _two_patch_walk():
    """A 6 s realistic walk from ice onto rock, and an untrained online classifier."""
    from thesislib.experiments.online.classifier import OnlineClassifier
    from thesislib.sim import REALISTIC_OPTIONS, CourseLayout, Patch, simulate_course

    layout = CourseLayout(
        (Patch("ice", 0.0, 0.55, -1.0, 1.0), Patch("rock", 0.55, 2.0, -1.0, 1.0)),
        start=(0.45, 0.0),
        heading=0.0,
        duration=6.0,
    )
    run = simulate_course(layout, 2, REALISTIC_OPTIONS)
    net = FeedForwardNetwork([240, 4, 14], seed=0)
    return run, OnlineClassifier(net, np.zeros(240), np.ones(240), window=20)


def _terrain_per_tick(rec, kind: str, run) -> np.ndarray:
    """The terrain index per tick from the per-terrain series ``terrain/<kind>/<name>`` (-1
    where none has a value): each series holds its terrain's index where it is drawn."""
    from thesislib.terrains import TERRAIN_NAMES

    ticks = np.rint(run.time * 1e9).astype(np.int64)
    out = np.full(len(ticks), -1)
    for name in TERRAIN_NAMES:
        df = rec.get(f"/terrain/{kind}/{name}")
        if df is None:
            continue
        values = _gappy_scalar(df)
        at = np.searchsorted(ticks, df["sim_time"].to_numpy())
        drawn = np.isfinite(values)
        assert (values[drawn] == TERRAIN_NAMES.index(name)).all(), name
        assert (out[at[drawn]] == -1).all(), f"two terrains at one tick ({name})"
        out[at[drawn]] = TERRAIN_NAMES.index(name)
    return out


def test_crossing_recording_holds_patches_robot_and_predictions(tmp_path):
    from thesislib.sim import REALISTIC_OPTIONS, simulate_course
    from thesislib.viz.recording import read_blueprint, record_crossing

    run, clf = _two_patch_walk()
    path = record_crossing(run, clf, tmp_path / "crossing.rrd")
    rec, bp = read_rrd(path), read_blueprint(path)
    assert {"/world/patches/0_ice", "/world/patches/1_rock"} <= set(rec)
    np.testing.assert_array_equal(_terrain_per_tick(rec, "true", run), run.truth)
    pred = _terrain_per_tick(rec, "predicted", run)
    expect = clf.predict_run(run).argmax(axis=1)
    assert (pred[:19] == -1).all()  # no prediction before the first full window
    np.testing.assert_array_equal(pred[19:], expect[19:])
    conf = _scalar(rec["/terrain/confidence"])
    assert ((conf > 0) & (conf <= 1)).all()
    assert len(rec["/terrain/log"]) >= 1
    legend = str(logged(rec["/terrain/legend"], "TextDocument:text", row=0))
    assert "ice → rock" in legend
    views = _views(bp)
    (view3d,) = [v for v in views.values() if v["class"] == "3D"]
    assert _first(view3d["EyeControls3D"], "EyeControls3D:tracking_entity")[0] == (
        "world/robot/trunk/trunk"
    )
    names = [v["name"] for v in views.values()]
    assert any("terrain" in n and "(" in n for n in names) and any("confidence" in n for n in names)
    _assert_shared_panels(bp, "sim_time")
    with pytest.raises(ValueError, match="keep_trajectory"):
        record_crossing(
            simulate_course(run.layout, 2, REALISTIC_OPTIONS, keep_trajectory=False), clf, path
        )
    # a switching walk's recording: the belief given, and the power the servos draw
    belief = np.full((len(run.truth), 14), 1 / 14)
    power = {"copper": run.electrical_parts[:, 0] / 0.1, "total": run.electrical / 0.1}
    path = record_crossing(run, None, tmp_path / "switching.rrd", probs=belief,
                           probs_label="belief", power=power)  # fmt: skip
    rec = read_rrd(path)
    np.testing.assert_allclose(_scalar(rec["/power/total"]), power["total"] / 1e3, rtol=1e-6)
    # the power plot's bound: what 18 datasheet servos draw at stall, and where the simulated
    # servos go beyond what one could give
    course = str(logged(rec["/terrain/legend"], "TextDocument:text", row=0))
    assert "18 servos at stall draw 2.33 kW" in course and "26.75 N m" in course
    np.testing.assert_allclose(_scalar(rec["/servo/beyond_envelope"]), run.beyond_envelope)
    names = [v["name"] for v in _views(read_blueprint(path)).values()]
    assert any("belief" in n for n in names) and any("power" in n and "(kW)" in n for n in names)
    with pytest.raises(ValueError, match=r"power\['total'\] must have shape"):
        record_crossing(run, None, path, probs=belief, power={"total": power["total"][:-1]})


# --------------------------------------------------------------------------- read at a glance (issue 26)
def _uuid_path(cell) -> str:
    import uuid

    return str(uuid.UUID(bytes=bytes(np.asarray(cell, dtype=np.uint8))))


def _overrides(bp, view_key: str) -> dict:
    """``{entity: {component: value}}`` of a view's visualizer overrides."""
    out: dict = {}
    prefix = f"{view_key}/ViewContents/overrides/"
    for key, df in bp.items():
        if key.startswith(prefix) and "/visualizers/" in key:
            entity = "/" + key[len(prefix) :].split("/visualizers/")[0]
            for col in df.columns:
                if ":" in col and not col.startswith("VisualizerInstruction"):
                    v = _first(df, col)
                    if v is not None:
                        out.setdefault(entity, {})[col] = v
    return out


def _colour(props: dict) -> np.ndarray:
    (col,) = [c for c in props if c.endswith(":colors")]
    rgba = int(np.asarray(props[col]).ravel()[0])  # rerun packs 0xRRGGBBAA
    return np.array([(rgba >> 24) & 255, (rgba >> 16) & 255, (rgba >> 8) & 255])


def _view_heights(bp) -> dict:
    """Each view's height in pixels on a 1366 x 768 screen (658 px under the viewer's top bar and
    time panel), from the blueprint's containers and their row shares (a view's own title bar,
    or in tabs the tab bar, and its time labels take 44 px of it)."""
    containers = {
        k.removeprefix("/"): df
        for k, df in bp.items()
        if k.startswith("/container/") and k.count("/") == 2
    }
    root = "container/" + _uuid_path(_first(bp["/viewport"], "ViewportBlueprint:root_container")[0])
    out = {}

    def walk(node, h):
        if node.startswith("view/"):
            out[f"/{node}"] = h
            return
        df = containers[node]
        kind = int(_first(df, "ContainerBlueprint:container_kind")[0])  # 1 tabs 2 hor. 3 vert.
        contents = list(_first(df, "ContainerBlueprint:contents"))
        shares = _first(df, "ContainerBlueprint:row_shares")
        shares = np.ones(len(contents)) if shares is None else np.asarray(shares, dtype=float)
        for k, child in enumerate(contents):
            if kind == 3:
                walk(child, h * shares[k] / shares.sum())
            else:
                walk(child, h)  # in tabs, the tab bar takes the place of the title bar

    walk(root, 658.0)
    return out


def _legend_entries(bp, key, series) -> int:
    """The legend's lines: one per distinct series name (series sharing a name share a line)."""
    over = _overrides(bp, key)
    names = set()
    for entity in series:
        props = over.get(entity, {})
        name = [v for c, v in props.items() if c.endswith(":names")]
        names.add(str(name[0][0]) if name else entity)
    return len(names)


def _assert_legends_fit_in_pixels(rec, bp):
    """Every plot leaves its legend's corner free at its height on a 1366 x 768 screen: 18 px
    per legend line and 24 px of margin, in the plot area (the view less its 44 px title bar
    and time labels)."""
    heights = _view_heights(bp)
    for key, view in _views(bp).items():
        if view.get("class") != "TimeSeries":
            continue
        series = _series_under(rec, view["origin"], view)
        if not bool(_first(view["PlotLegend"], "PlotLegend:visible")[0]):
            assert len(series) == 1, view["name"]
            continue
        lo, hi = _first(view["ScalarAxis"], "ScalarAxis:range")[0]
        data = np.concatenate(list(series.values()))
        data = data[np.isfinite(data)]
        free = (hi - data.max()) / (hi - lo)  # top corners: above the data
        if int(_first(view["PlotLegend"], "PlotLegend:corner")[0]) in (3, 4):
            free = (data.min() - lo) / (hi - lo)
        need = (18 * _legend_entries(bp, key, series) + 24) / (heights[key] - 44)
        assert free >= need - 1e-6, (view["name"], free, need, heights[key])
        _assert_short_tick_labels(view, heights[key])


def _assert_short_tick_labels(view, height_1366):
    """The y range keeps the viewer's tick labels at 1 or 2 characters at both screen sizes:
    values within (-9.5, 99.5), and at most ``MAX_PX_PER_UNIT`` (160) px per unit on a 1920 x
    1080 screen (the viewer labels 0.1 steps from about 20 px apart: "0.5", "-0.3" widen the y
    gutter and shift the time axis; measured in screenshots of rerun 0.41's web viewer)."""
    from thesislib.viz.recording.rrd import MAX_PX_PER_UNIT

    lo, hi = _first(view["ScalarAxis"], "ScalarAxis:range")[0]
    assert -9.5 <= lo < hi <= 99.5, (view["name"], lo, hi)
    plot_1920 = height_1366 * 970 / 658 - 44
    assert plot_1920 / (hi - lo) <= MAX_PX_PER_UNIT * 1.01, (view["name"], lo, hi, plot_1920)


def _assert_stacked_time_axes_line_up(bp, end_ns=None):
    """Every time series view of a blueprint shows the same time range (so, with short y
    labels, their time axes line up to the pixel); ``end_ns``: the last time shown."""
    ranges = []
    for view in _views(bp).values():
        if view.get("class") != "TimeSeries":
            continue
        assert "TimeAxis" in view, view["name"]  # else each plot fits its own data
        (rng,) = _first(view["TimeAxis"], "TimeAxis:view_range")
        ranges.append(rng)
    assert len(ranges) >= 2 and all(r == ranges[0] for r in ranges), ranges
    if end_ns is not None:
        assert ranges[0]["start"] == 0 and end_ns <= ranges[0]["end"] <= end_ns * 1.05


def test_gait_views_colour_each_series_and_show_each_legend_entry(gait_ice):
    from thesislib.sim import SENSOR_NAMES
    from thesislib.viz.recording import read_blueprint
    from thesislib.viz.recording.gait import OVERLAP_TOL

    rec, bp = read_rrd(gait_ice), read_blueprint(gait_ice)
    views = {v["origin"]: (k, v) for k, v in _views(bp).items()}
    for origin in ("sensors/foot_contact", "cpg"):
        key, view = views[origin]
        over = _overrides(bp, key)
        series = _series_under(rec, origin, view)
        assert set(over) == set(series), origin  # every series styled, named
        colours = [tuple(_colour(over[e])) for e in series]
        assert len(set(colours)) == len(series), (origin, colours)  # FLh and FRf too
    cpg = _overrides(bp, views["cpg"][0])
    assert [cpg[e]["SeriesLines:names"][0] for e in ("/cpg/o1", "/cpg/o2")] == ["o1", "o2"]
    legs = [n for n in SENSOR_NAMES if n.startswith("A")]
    for origin in (
        "sensors/angles/thoraco_TC",
        "sensors/angles/coxa_CTr",
        "sensors/angles/femur_FTi",
    ):
        key, view = views[origin]
        shown = _series_under(rec, origin, view)
        everything = _series_under(rec, origin)
        assert len(everything) == 6 and 1 <= len(shown) < 6  # tripod legs lie on one another
        over = _overrides(bp, key)
        assert set(over) == set(shown)
        colours = [tuple(_colour(over[e])) for e in shown]
        assert len(set(colours)) == len(shown)
        # every leg is named in exactly one legend entry, and that entry's curve is its own
        # (within the tolerance) and visibly apart from the other entries' curves
        named = [over[e]["SeriesLines:names"][0] for e in shown]
        words = [w.strip("(≈,)") for n in named for w in n.split()]
        mine = sorted(w for w in words if w in legs)
        assert mine == sorted(k.rsplit("/", 1)[1] for k in everything), named
        for e, name in zip(shown, named, strict=True):
            for leg in [w.strip("(≈,)") for w in name.split()][1:]:
                if not leg:
                    continue
                curve = everything[f"/{origin}/{leg}"]
                assert np.abs(curve - shown[e]).max() < OVERLAP_TOL
        keys = list(shown)
        for a in range(len(keys)):
            for b in range(a + 1, len(keys)):
                assert np.abs(shown[keys[a]] - shown[keys[b]]).max() >= OVERLAP_TOL
    _assert_legends_fit_in_pixels(rec, bp)


def test_training_view_colours_train_and_validation_apart(tmp_path):
    from thesislib.viz.recording import read_blueprint

    X, y = make_xor(0)
    path = tmp_path / "train.rrd"
    record_training(FeedForwardNetwork([2, 6, 1], seed=1), X[:100], y[:100], path, epochs=1)
    bp = read_blueprint(path)
    for key, view in _views(bp).items():
        if view.get("class") != "TimeSeries":
            continue
        over = _overrides(bp, key)
        group = view["origin"].rsplit("/", 1)[1]
        train, val = (over[f"/metrics/{group}/{k}_{group}"] for k in ("train", "val"))
        assert np.abs(_colour(train).astype(int) - _colour(val)).sum() > 150, group
        assert [train["SeriesLines:names"][0], val["SeriesLines:names"][0]] == [
            "training",
            "validation",
        ]
    # a small net's neurons: a fixed size on screen (negative radii: UI points), >= 10 px across
    rec = read_rrd(path)
    radii = np.asarray(rec["/network/neurons"]["Points2D:radii"].iloc[0])
    assert len(radii) == 2 + 6 + 1 and (radii <= -5.0).all()


def test_pruned_layer_neurons_grow_when_few_are_left():
    from thesislib.viz.recording.network_views import neuron_radii

    net = FeedForwardNetwork([2, 100, 1], seed=0)
    r = neuron_radii(net)
    assert (r[2:102] > 0).all() and r[2:102].max() < 0.02  # 100 dots: scene units, apart
    mask = np.zeros(net.weights[0].shape, dtype=bool)
    mask[:, [j for j in range(100) if j % 10]] = True  # 10 of 100 hidden neurons stay
    net.remove_synapses(0, mask)
    r = neuron_radii(net)
    assert len(r) == 2 + 10 + 1 and (r <= -5.0).all()  # 10 px across, not 2 px specks


def test_pruning_view_plots_log10_synapses(tmp_path):
    from thesislib.viz.recording import record_pruning

    steps, history = _synthetic_pruning_run()
    path = tmp_path / "prune.rrd"
    df = record_pruning(steps, history, path)
    rec = read_rrd(path)
    np.testing.assert_allclose(
        _scalar(rec["/pruning/synapses/accepted_net"]), np.log10(df["accepted net synapses"])
    )
    np.testing.assert_allclose(
        _scalar(rec["/pruning/synapses/synapses_left"]), np.log10(history["synapses left"])
    )
    np.testing.assert_array_equal(df["accepted net synapses"], [s.n_synapses for s in steps])


@pytest.fixture(scope="module")
def crossings(tmp_path_factory):
    """A two-patch walk recorded twice: with a classifier, and as a switching mission whose
    belief has a 2 s gap (NaN rows) and whose power is given."""
    from thesislib.viz.recording import record_crossing

    run, clf = _two_patch_walk()
    out = tmp_path_factory.mktemp("crossing")
    crossing = record_crossing(run, clf, out / "crossing.rrd")
    rng = np.random.default_rng(0)
    belief = rng.dirichlet(np.ones(14), size=len(run.truth))
    belief[:5] = np.nan  # no belief yet
    belief[25:45] = np.nan  # a 2 s gap
    power = {"copper": run.electrical_parts[:, 0] / 0.1, "total": run.electrical / 0.1}
    switching = record_crossing(run, None, out / "switching.rrd", probs=belief,
                                probs_label="belief", power=power)  # fmt: skip
    return run, clf, belief, crossing, switching


def test_crossing_views_tell_true_from_predicted_and_name_the_terrain(crossings):
    from thesislib.terrains import TERRAIN_NAMES
    from thesislib.viz.recording import read_blueprint

    run, clf, _, path, _ = crossings
    rec, bp = read_rrd(path), read_blueprint(path)
    views = {v["origin"]: (k, v) for k, v in _views(bp).items()}
    over = _overrides(bp, views["terrain"][0])
    shown = [k for k in rec if k.startswith(("/terrain/true/", "/terrain/predicted/"))]
    assert shown and set(shown) <= set(over)
    for entity in shown:
        kind, name = entity.split("/")[2:]
        assert name in TERRAIN_NAMES
        props = over[entity]
        # one legend line per terrain, named by it: the band and the dots share the name
        assert [v for c, v in props.items() if c.endswith(":names")][0][0] == name
        if kind == "true":
            assert props["SeriesLines:widths"][0] >= 2 * 3.0  # a band the dots sit inside
        else:
            assert "SeriesPoints:markers" in props  # dots, not a second line on the first
        other = f"/terrain/{'predicted' if kind == 'true' else 'true'}/{name}"
        if other in over:  # the same terrain's band and dots: one hue, the dots darker
            a, b = _colour(props).astype(int), _colour(over[other]).astype(int)
            assert np.abs(a - b).sum() < 200
    assert {"/terrain/true/ice", "/terrain/true/rock"} <= set(shown)
    # per tick, by name: the true terrain and the prediction (text panel and 3D label)
    probs = clf.predict_run(run)
    now = [t[0] for t in rec["/terrain/now"]["TextDocument:text"]]
    labels = [t[0] for t in rec["/world/label"]["Points3D:labels"]]
    assert len(now) == len(labels) == len(run.truth)
    for k in (0, 19, 30, len(run.truth) - 1):
        true_name = TERRAIN_NAMES[run.truth[k]]
        assert f"true:** {true_name}" in now[k] and f"true: {true_name}" in labels[k]
        if np.isfinite(probs[k]).all():
            guess = TERRAIN_NAMES[probs[k].argmax()]
            assert f"predicted:** {guess}" in now[k] and f"predicted: {guess}" in labels[k]
        else:
            assert "predicted:** none" in now[k]
    # the label sits above the trunk
    trunk = logged(rec["/world/robot/trunk"], "Transform3D:translation")
    above = logged(rec["/world/label"], "Points3D:positions")
    assert np.all(above[:, 2] > trunk[:, 2].min() + 0.1)
    assert np.abs(above[-1, :2] - trunk[-1, :2]).max() < 0.05
    assert {v["origin"] for _, v in views.values()} >= {"terrain/now", "terrain/legend"}


def test_crossing_and_switching_3d_views_have_their_own_titles(crossings):
    from thesislib.viz.recording import read_blueprint

    *_, crossing, switching = crossings
    titles = [
        [v["name"] for v in _views(read_blueprint(p)).values() if v["class"] == "3D"]
        for p in (crossing, switching)
    ]
    assert titles == [
        ["walk across patches: online classifier"],
        ["gait switching mission: belief and gait (no gait switch in this walk)"],
    ]


@pytest.mark.parametrize("which", ["crossing", "switching"])
def test_stacked_plots_share_the_walks_time_range(crossings, which):
    from thesislib.viz.recording import read_blueprint

    run, *_ = crossings
    path = crossings[3] if which == "crossing" else crossings[4]
    bp = read_blueprint(path)
    plots = [v for v in _views(bp).values() if v.get("class") == "TimeSeries"]
    assert len(plots) == (2 if which == "crossing" else 4)  # the switching view: power tabs
    _assert_stacked_time_axes_line_up(bp, int(np.rint(run.time[-1] * 1e9)))
    _assert_legends_fit_in_pixels(read_rrd(path), bp)


def test_a_gap_in_the_belief_breaks_the_confidence_line(crossings):
    run, _, belief, _, path = crossings
    conf = read_rrd(path)["/terrain/confidence"]
    t = conf["sim_time"].to_numpy()
    ticks = np.rint(run.time * 1e9).astype(np.int64)
    values = _gappy_scalar(conf)
    # a value at every tick with a belief, one empty row (a clear) where the gap starts, and
    # nothing else inside the gap nor before the first belief
    assert list(t[np.isnan(values)]) == [ticks[25]]
    np.testing.assert_array_equal(t[np.isfinite(values)], ticks[np.isfinite(belief).all(axis=1)])
    np.testing.assert_allclose(values[np.isfinite(values)], belief[5:25].max(axis=1).tolist()
                               + belief[45:].max(axis=1).tolist(), rtol=1e-6)  # fmt: skip
    log = [x[0] for x in read_rrd(path)["/terrain/log"]["TextLog:text"]]
    assert "belief: none (no prediction)" in log


def test_the_events_panel_shows_the_latest_first_and_text_panels_get_room(crossings):
    from thesislib.viz.recording import read_blueprint

    for path in crossings[3:]:
        bp = read_blueprint(path)
        heights = _view_heights(bp)
        views = _views(bp)
        assert not [v for v in views.values() if v["class"] == "TextLog"]
        (events,) = [k for k, v in views.items() if v["origin"] == "terrain/events"]
        assert views[events]["class"] == "TextDocument" and heights[events] >= 10 * 20
        for k, v in views.items():
            if v["class"] == "TextDocument":
                assert heights[k] >= 80, v["name"]
        rec = read_rrd(path)
        log = [x[0] for x in rec["/terrain/log"]["TextLog:text"]]
        docs = [t[0] for t in rec["/terrain/events"]["TextDocument:text"]]
        assert log[-1] in docs[-1].splitlines()[0]  # the newest event on the first line
        assert all(len(d.splitlines()) <= 13 for d in docs)


def _leaving_walk():
    """A walk that leaves its 0.8 m wide course sideways (the wave gait drifts off at 11 s)."""
    from thesislib.sim import REALISTIC_OPTIONS, CourseLayout, Patch, simulate_course

    patches = (Patch("ice", 0, 1.2, -0.4, 0.4), Patch("rock", 1.2, 2.4, -0.4, 0.4),
               Patch("mud", 2.4, 5.5, -0.4, 0.4))  # fmt: skip
    layout = CourseLayout(patches, start=(0.45, 0.0), heading=0.0, duration=16.0)
    return simulate_course(layout, 1, REALISTIC_OPTIONS, gait="wave")


def test_a_walk_that_leaves_the_course_stops_at_the_edge_and_says_so(tmp_path):
    from thesislib.viz.recording import read_blueprint, record_crossing

    run = _leaving_walk()
    off = np.flatnonzero(run.truth < 0)
    assert len(off) and off[0] < len(run.truth) - 10  # it does leave, well before the end
    rng = np.random.default_rng(1)
    probs = rng.dirichlet(np.ones(14), size=len(run.truth))
    path = record_crossing(run, None, tmp_path / "leaves.rrd", probs=probs, probs_label="belief")
    rec, bp = read_rrd(path), read_blueprint(path)
    ticks = np.rint(run.time * 1e9).astype(np.int64)
    edge = ticks[off[0]]
    for entity, df in rec.items():  # nothing at or after the first tick off the course
        if "sim_time" in df.columns and df["sim_time"].notna().any():
            assert df["sim_time"].max() < edge, entity
    truth = _terrain_per_tick(rec, "true", run)
    np.testing.assert_array_equal(truth[: off[0]], run.truth[: off[0]])
    log = [x[0] for x in rec["/terrain/log"]["TextLog:text"]]
    assert "left the course" in log[-1] and f"t = {run.time[off[0]]:.1f} s" in log[-1]
    assert not [x for x in log if "boundary" in x and ("wood" in x or "off the course" in x)]
    course = str(logged(rec["/terrain/legend"], "TextDocument:text", row=0))
    assert "left the course" in course
    now = [t[0] for t in rec["/terrain/now"]["TextDocument:text"]]
    assert len(now) == off[0] and not [x for x in now if "true:** wood" in x]
    _assert_stacked_time_axes_line_up(bp, int(ticks[off[0] - 1]))


def test_off_the_course_is_never_a_terrain():
    from thesislib.terrains import TERRAIN_NAMES
    from thesislib.viz.recording.crossing_views import OFF_COURSE, event_lines, terrain_name

    assert terrain_name(-1) == OFF_COURSE != TERRAIN_NAMES[-1]
    truth = np.array([3, 3, -1])
    events = event_lines(truth, np.array([-1, -1, -1]), np.full(3, np.nan), np.zeros(3, int),
                         ("tripod",), "predicted", None)  # fmt: skip
    assert [e[1] for e in events] == [f"boundary: {TERRAIN_NAMES[3]} -> off the course"]


def test_gait_views_line_up_their_time_axes(gait_ice):
    from thesislib.viz.recording import read_blueprint

    bp = read_blueprint(gait_ice)
    _assert_stacked_time_axes_line_up(bp)
    _assert_legends_fit_in_pixels(read_rrd(gait_ice), bp)


def test_a_walk_stops_at_its_last_sound_tick_or_at_the_edge():
    from types import SimpleNamespace

    from thesislib.viz.recording.crossing_views import walk_end

    t = np.arange(1, 11) * 0.1
    run = SimpleNamespace(truth=np.array([2] * 10), time=t, sound_ticks=10)
    assert walk_end(run) == (10, None)
    run.sound_ticks = 6  # broke down after 6 ticks, still on the course
    n, why = walk_end(run)
    assert n == 6 and "broke down after t = 0.6 s" in why
    run.truth = np.array([2, 2, 2, 2, -1, -1, 2, 2, 2, 2])  # left the course first
    n, why = walk_end(run)
    assert n == 4 and "left the course at t = 0.5 s" in why
