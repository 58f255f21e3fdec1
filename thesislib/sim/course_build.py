"""A :class:`~thesislib.sim.course.CourseLayout` built for MuJoCo: the seeded draw of a walk
(each patch's noised terrain and heightfield, the start-up phase, the control noise) and the
compiled model (AMOS II and one heightfield geom per patch, :func:`course_model`), with the
ground's height and the feet's depth in soft patches (:func:`thesislib.sim.walk.simulate_course`
uses them)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from ..checks import check_type
from ..robot import AMOS2_SCENE
from ..robot.cpg import cpg_period
from ..robot.sensors import N_ANGLES, SENSOR_NAMES
from ..terrains import terrain_noise
from .batch import RunOptions
from .course import CourseLayout
from .model import FIELD_CELL, _base, terraced_field
from .physics import PARTS, terrain_physics
from .profiles import ground_physics

__all__ = ["course_model"]


@dataclass(frozen=True)
class _CourseDraw:
    features: np.ndarray  # (n_patches, 5) raw noised features
    physics: dict  # terrain_physics of them
    fields: list  # (nrow, ncol) in [0, 1] per patch
    warmup: int
    ctrl_noise: np.ndarray | None
    sensor_seed: int


def _draw_course(layout: CourseLayout, seed: int, options: RunOptions) -> _CourseDraw:
    rng = np.random.default_rng([seed, 11])
    feat_rng, field_rng, phase_rng, ctrl_rng = rng.spawn(4)
    feats = np.stack(
        [
            terrain_noise(
                p.terrain,
                layout.terrain_noise,
                seed=feat_rng,
                distribution="uniform",
                simulated=True,
            )  # fmt: skip
            for p in layout.patches
        ]
    )
    fields = []
    for p in layout.patches:
        nrow = int(round((p.y1 - p.y0) / FIELD_CELL)) + 1
        ncol = int(round((p.x1 - p.x0) / FIELD_CELL)) + 1
        fields.append(terraced_field(field_rng, nrow, ncol))
    warmup = 0
    if options.random_phase:
        warmup = 30 + int(phase_rng.integers(int(np.ceil(cpg_period(options.cpg)))))
    n = layout.n_samples
    ctrl = (
        ctrl_rng.standard_normal((n, 18)) * options.control_noise
        if options.control_noise > 0
        else None
    )
    phys = ground_physics(terrain_physics(feats), layout.terrains, options.physics, _base().foot)
    return _CourseDraw(
        features=feats,
        physics=phys,
        fields=fields,
        warmup=warmup,
        ctrl_noise=ctrl,
        sensor_seed=int(rng.integers(2**63)),
    )


def course_model(layout: CourseLayout, draw: _CourseDraw | None = None) -> mujoco.MjModel:
    """The MuJoCo model of a layout: AMOS II and one heightfield geom per patch.

    Without ``draw`` the patches are flat and carry their terrains' noise-free parameters.
    """
    check_type(layout, "layout", CourseLayout)
    if draw is None:
        drawn = _draw_course(layout, 0, RunOptions())
        draw = replace(drawn, fields=[np.zeros_like(f) for f in drawn.fields])
    return _compile(layout, draw)


def _compile(layout: CourseLayout, draw: _CourseDraw) -> mujoco.MjModel:
    spec = _spec_template()
    floor = spec.geom("floor")
    material = floor.material
    floor_z = float(floor.pos[2])
    for pair in list(spec.pairs):  # every pair is replaced by the patches' own
        spec.delete(pair)
    spec.delete(floor)
    spec.delete(spec.geom("plane"))
    spec.delete(spec.hfield("terrain"))
    for s in SENSOR_NAMES[N_ANGLES:]:
        for name in (s, f"plane_{s}"):  # contact with any patch or its plane (the deeper counts)
            sensor = spec.sensor(name)
            sensor.reftype = mujoco.mjtObj.mjOBJ_UNKNOWN
            sensor.refname = ""
    phys = draw.physics
    legs = ("rf", "rm", "rh", "lf", "lm", "lh")
    for i, (p, f) in enumerate(zip(layout.patches, draw.fields, strict=True)):
        amp = max(float(phys["amplitude"][i]), 1e-4)
        h = spec.add_hfield()
        h.name = f"patch{i}"
        h.nrow, h.ncol = f.shape
        h.size = [(p.x1 - p.x0) / 2, (p.y1 - p.y0) / 2, amp, 0.05]
        h.userdata = (f * 0 + 0.5).ravel().tolist()  # replaced after compiling (no normalising)
        g = spec.worldbody.add_geom()
        g.name = f"patch{i}_{p.terrain}"
        g.type = mujoco.mjtGeom.mjGEOM_HFIELD
        g.hfieldname = h.name
        # a patch too soft to carry the feet is out of reach: the robot stands on the plane
        z = floor_z if phys["supported"][i] else -1.0
        g.pos = [(p.x0 + p.x1) / 2, (p.y0 + p.y1) / 2, z]
        g.contype, g.conaffinity = 0, 0
        g.material = material
        # the ground plane under the patch (its own geom: its friction depends on the patch)
        b = spec.worldbody.add_geom()
        b.name = f"patch{i}_plane"
        b.type = mujoco.mjtGeom.mjGEOM_BOX
        depth = float(phys["plane_half_depth"][i]) if "plane_half_depth" in phys else 0.05
        b.size = [(p.x1 - p.x0) / 2, (p.y1 - p.y0) / 2, depth]
        b.pos = [(p.x0 + p.x1) / 2, (p.y0 + p.y1) / 2, -depth]
        b.contype, b.conaffinity = 0, 0
        b.rgba = [0.3, 0.3, 0.3, 1.0]
        for ground, gname in (("floor", g.name), ("plane", b.name)):
            for part in PARTS:
                key = f"{part}_{ground}"
                for geom in [f"foot_{leg}" for leg in legs] if part == "foot" else [part]:
                    pr = spec.add_pair()
                    pr.name = f"{gname}_{geom}"
                    pr.geomname1, pr.geomname2 = geom, gname
                    pr.condim = 3
                    mu = float(phys[f"{key}_friction"][i])
                    pr.friction = [mu, mu, 0.005, 0.0001, 0.0001]
                    pr.solref = [float(v) for v in phys[f"{key}_solref"][i]]
                    d = float(phys[f"{key}_impedance"][i])
                    pr.solimp = [d, d, 0.001, 0.5, 2.0]
                    if f"{key}_solimp" in phys:  # yielding ground (profiles.ground_physics)
                        pr.solimp = [float(v) for v in phys[f"{key}_solimp"][i]]
                    pr.solreffriction = [0.02, 1.0]
    model = spec.compile()
    for i, f in enumerate(draw.fields):
        hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, f"patch{i}")
        adr = model.hfield_adr[hid]
        model.hfield_data[adr : adr + f.size] = f.ravel()
    return model


def _spec_template() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(AMOS2_SCENE))
    return spec


def _ground_height(layout: CourseLayout, draw: _CourseDraw, xy: np.ndarray) -> np.ndarray:
    """Surface height (m) of the ground that carries a foot at points ``xy`` (n, 2): a patch's
    terrain above the plane (0 off the patches and on patches too soft to carry a foot)."""
    out = np.zeros(len(xy))
    idx = layout.patch_at(xy)
    floor_z = _base().floor_z
    for i, (p, f) in enumerate(zip(layout.patches, draw.fields, strict=True)):
        m = idx == i
        if not m.any() or not draw.physics["supported"][i]:
            continue
        c = np.clip(np.rint((xy[m, 0] - p.x0) / FIELD_CELL).astype(int), 0, f.shape[1] - 1)
        r = np.clip(np.rint((xy[m, 1] - p.y0) / FIELD_CELL).astype(int), 0, f.shape[0] - 1)
        out[m] = floor_z + f[r, c] * max(float(draw.physics["amplitude"][i]), 1e-4)
    return out


def _mesh_depth(layout: CourseLayout, draw: _CourseDraw, foot_pos: np.ndarray) -> np.ndarray:
    """Penetration of the feet into patches too soft to carry them (NaN elsewhere), from the
    geometry (:func:`~thesislib.sim.batch.mesh_depth`); ``foot_pos`` (n, 6, 3)."""
    from .batch import mesh_depth

    base = _base()
    out = np.full(foot_pos.shape[:-1], np.nan)
    idx = layout.patch_at(foot_pos[..., :2].reshape(-1, 2)).reshape(foot_pos.shape[:-1])
    for i, (p, f) in enumerate(zip(layout.patches, draw.fields, strict=True)):
        m = idx == i
        if not m.any() or draw.physics["supported"][i]:
            continue
        amp = float(draw.physics["amplitude"][i])
        centre = ((p.x0 + p.x1) / 2, (p.y0 + p.y1) / 2)
        half = ((p.x1 - p.x0) / 2, (p.y1 - p.y0) / 2)
        out[m] = mesh_depth(base, f, amp, foot_pos, centre, half)[m]
    return out
