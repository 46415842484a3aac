"""Leg clearance: segment distances against brute force, the distance rows against finite differences of
the distance along a Pinocchio-integrated motion, and the capsules against MuJoCo's own geom distances."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb
from surena_sim.leg_clearance import HIP_LINKS, LegClearance, _depth_below, closest_points, leg_capsules


def _brute(a0, a1, b0, b1, n=801):
    s = np.linspace(0.0, 1.0, n)
    pa = a0 + np.outer(s, a1 - a0)
    pb = b0 + np.outer(s, b1 - b0)
    d = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
    return float(d.min())


def test_closest_points_match_brute_force() -> None:
    rng = np.random.default_rng(3)
    a0, a1, b0, b1 = (rng.normal(size=(200, 3)) for _ in range(4))
    # a few degenerate ones: points, parallel segments
    a1[:10] = a0[:10]
    b1[10:20] = b0[10:20] + (a1[10:20] - a0[10:20])
    pa, pb = closest_points(a0, a1, b0, b1)
    got = np.linalg.norm(pa - pb, axis=1)
    want = np.array([_brute(a0[i], a1[i], b0[i], b1[i]) for i in range(len(a0))])
    # the brute force samples the segments: it can only be longer, by at most the sampling step
    assert np.all(got <= want + 1e-9)
    step = np.maximum(np.linalg.norm(a1 - a0, axis=1), np.linalg.norm(b1 - b0, axis=1)) / 800
    assert np.all(want - got <= 2 * step + 1e-9)


@pytest.fixture(scope="module")
def models():
    mj = rb.load_mujoco_model()
    return mj, rb.pinocchio_model()


def _capsules(mj):
    return {s: leg_capsules(mj, f"{s}_hip_yaw_link") for s in rb.SIDES}


def test_capsules_cover_the_leg_geoms(models) -> None:
    """Thigh, shank, ankle and foot of each leg (no hip links); the sole box lies inside its capsules."""
    mj, _ = models
    caps = _capsules(mj)
    names = [c.frame for c in caps["left"]]
    assert names[:3] == ["left_thigh", "left_shank", "left_ankle_link"]
    sole = [c for c in caps["left"] if c.frame == "left_foot"]
    assert len(names) == 3 + len(sole) and len(sole) >= 2
    geom = mj.geom("left_sole_geom")
    half, centre = mj.geom_size[geom.id], mj.geom_pos[geom.id]
    # every point of the box (corners, edges, faces, inside) lies within some capsule
    rng = np.random.default_rng(3)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    unit = np.vstack(
        [corners, rng.uniform(-1, 1, (400, 3)), np.clip(rng.uniform(-1.5, 1.5, (400, 3)), -1, 1)]
    )
    points = centre + unit * half  # the geom is not rotated in its body (checked)
    assert np.allclose(mj.geom_quat[geom.id], [1, 0, 0, 0])
    p0 = np.array([c.p0_in_body for c in sole])
    p1 = np.array([c.p1_in_body for c in sole])
    radius = np.array([c.radius_m for c in sole])
    for p in points:
        d = p1 - p0
        t = np.clip(np.einsum("ij,ij->i", p - p0, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        gap = np.linalg.norm(p - (p0 + t[:, None] * d), axis=1) - radius
        assert gap.min() <= 1e-12, p
    # and the cover stays close to the box: no capsule reaches farther than (sqrt 2 - 1) c past its faces
    reach = np.max(np.abs(np.vstack([p0, p1]) - centre), axis=0) + radius.max()
    assert np.all(reach <= half + radius.max() + 1e-12)
    assert radius.max() == pytest.approx(math.sqrt(2.0) * half.min())


def _distance(lc: LegClearance, model, data, q) -> float:
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    # each capsule's ends placed by its frame (Pinocchio's own SE3 action, not the module's batched pass)
    ends = {
        side: (
            np.array([data.oMf[i].act(p) for i, p in zip(ids, p0, strict=True)]),
            np.array([data.oMf[i].act(p) for i, p in zip(ids, p1, strict=True)]),
            radius,
        )
        for side, (ids, p0, p1, radius) in lc._caps.items()
    }
    (a0, a1, ra), (b0, b1, rb_) = ends["left"], ends["right"]
    best = np.inf
    for i in range(len(ra)):
        for j in range(len(rb_)):
            pa, pb = closest_points(a0[i : i + 1], a1[i : i + 1], b0[j : j + 1], b1[j : j + 1])
            best = min(best, float(np.linalg.norm(pa - pb)) - ra[i] - rb_[j])
    return best


def test_row_predicts_the_distance_acceleration(models) -> None:
    """n . ((J_a - J_b) qdd + drift) equals the second derivative of the closest distance (finite
    differences of the distance along q(t) = q + v t + qdd t^2 / 2, integrated by Pinocchio)."""
    mj, model = models
    data = model.createData()
    lc = LegClearance(model, _capsules(mj), rows=1, activation_m=10.0, horizon_s=0.1, acc_max=1e9)
    q = rb.mj_to_pin_q(mj.key("stand").qpos.copy())
    rng = np.random.default_rng(7)
    # the left leg lifted (its sole 3 cm from the right leg), and a random motion
    idx = {
        n: model.joints[model.getJointId(n)].idx_q for n in ("left_hip_roll", "left_hip_pitch", "left_knee")
    }
    q[idx["left_hip_roll"]] = 0.0
    q[idx["left_hip_pitch"]] = -0.5
    q[idx["left_knee"]] = 0.9
    v = np.zeros(model.nv)
    v[6:] = rng.normal(scale=0.5, size=model.nv - 6)
    qdd = np.zeros(model.nv)
    qdd[6:] = rng.normal(scale=3.0, size=model.nv - 6)
    pin.computeAllTerms(model, data, q, v)
    pin.updateFramePlacements(model, data)
    (pair,) = lc.closest_pairs(data, v, "left")
    assert 0.0 < pair.distance_m < 0.1
    h = 1e-4
    ds = []
    for t in (-h, 0.0, h):
        dq = v * t + 0.5 * qdd * t * t
        ds.append(_distance(lc, model, model.createData(), pin.integrate(model, q, dq)))
    fd_rate = (ds[2] - ds[0]) / (2 * h)
    fd_acc = (ds[0] - 2 * ds[1] + ds[2]) / (h * h)
    assert ds[1] == pytest.approx(pair.distance_m, abs=1e-9)
    assert pair.rate_mps == pytest.approx(fd_rate, rel=1e-3, abs=1e-5)
    # the row neglects the turn of the normal between the closest points: small at this distance
    assert float(pair.row @ qdd) + pair.drift_mps2 == pytest.approx(fd_acc, rel=0.05, abs=0.05)
    # write() turns it into the bound d + d' T + d'' T^2 / 2 >= d_min
    C, low = np.zeros((2, model.nv)), np.zeros(2)
    lc2 = LegClearance(model, _capsules(mj), rows=2, activation_m=10.0, horizon_s=0.1, acc_max=1e9)
    lc2.write(data, v, "left", C, low)
    T = 0.1
    assert np.allclose(C[0], pair.row)
    want = 2 / T**2 * (lc2.min_distance_m - pair.distance_m - pair.rate_mps * T) - pair.drift_mps2
    assert low[0] == pytest.approx(want)


def test_capsule_distance_tracks_mujoco(models) -> None:
    """On random leg postures the capsule distance and MuJoCo's geom distance (same legs) agree within the
    capsules' approximation of the sole box (a few cm), and both see the same contacts."""
    mj, model = models
    data = model.createData()
    lc = LegClearance(model, _capsules(mj))
    md = mujoco.MjData(mj)
    rng = np.random.default_rng(11)
    names = ["thigh_geom", "shank_geom", "ankle_geom", "sole_geom"]
    pairs = [(mj.geom("left_" + a).id, mj.geom("right_" + b).id) for a in names for b in names]
    diffs = []
    for _ in range(30):
        md.qpos[:] = mj.key("stand").qpos
        for j in ("left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle_roll"):
            jj = mj.joint(j)
            md.qpos[jj.qposadr[0]] = rng.uniform(*jj.range) * 0.6
        mujoco.mj_forward(mj, md)
        true = min(mujoco.mj_geomDistance(mj, md, a, b, 1.0, None) for a, b in pairs)
        mine = _distance(lc, model, data, rb.mj_to_pin_q(md.qpos.copy()))
        diffs.append(mine - true)
    diffs = np.array(diffs)
    # the capsules contain the geoms: their distance is never above MuJoCo's, and stays within a few cm
    assert np.all(diffs <= 1e-6)
    assert np.all(diffs > -0.06)


def _exact(mj, model, rows=4, activation_m=0.3):
    caps = {s: leg_capsules(mj, f"{s}_hip_yaw_link", skip_depth=0) for s in rb.SIDES}
    return LegClearance(
        model,
        caps,
        rows=rows,
        activation_m=activation_m,
        geom_model=mj,
        lifted_min_depth=HIP_LINKS,
        horizon_s=0.1,
    )


def _leg_geoms(mj, side: str, min_depth: int) -> list[int]:
    root = mj.body(f"{side}_hip_yaw_link").id
    depths = [_depth_below(mj, int(mj.geom_bodyid[g]), root) for g in range(mj.ngeom)]
    return [g for g, d in enumerate(depths) if d is not None and d >= min_depth]


def test_exact_distances_are_mujocos(models) -> None:
    """With exact geometry the rows' distances are MuJoCo's own geom distances at the posture (its kinematics
    from qpos, not the Pinocchio placements the rows use): the ``rows`` closest (lifted leg below the hip
    links, every geom of the stance leg, the hip-roll box included), closest first, with the closest
    points' normal."""
    mj, model = models
    lc = _exact(mj, model)
    data, md = model.createData(), mujoco.MjData(mj)
    rng = np.random.default_rng(5)
    lifted, stance = _leg_geoms(mj, "left", HIP_LINKS), _leg_geoms(mj, "right", 0)
    assert mj.geom("right_hip_roll_geom").id in stance and mj.geom("left_hip_roll_geom").id not in lifted
    compared = hip = 0
    for _ in range(40):
        md.qpos[:] = mj.key("stand").qpos
        for j in ("left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle_roll"):
            jj = mj.joint(j)
            md.qpos[jj.qposadr[0]] = rng.uniform(*jj.range) * 0.7
        mujoco.mj_forward(mj, md)
        pin.computeAllTerms(model, data, rb.mj_to_pin_q(md.qpos.copy()), np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        got = lc.closest_pairs(data, np.zeros(model.nv), "left")
        want = sorted(mujoco.mj_geomDistance(mj, md, a, b, 0.3, None) for a in lifted for b in stance)
        want = [w for w in want if w < 0.3][:4]
        assert [p.distance_m for p in got] == pytest.approx(want, abs=1e-9)
        compared += len(got)
        box = mj.geom("right_hip_roll_geom").id
        hip += any(
            w == pytest.approx(mujoco.mj_geomDistance(mj, md, a, box, 0.3, None))
            for w in want[:1]
            for a in lifted
        )
    assert compared > 40 and hip > 0  # pairs within reach, the stance hip-roll box among the closest


def test_exact_row_predicts_the_distance_acceleration(models) -> None:
    """The exact rows' rate and acceleration are those of MuJoCo's geom distance along a motion (finite
    differences; the lifted leg folded, its sole 1.6 cm from the stance shank)."""
    mj, model = models
    lc = _exact(mj, model, rows=1)
    md = mujoco.MjData(mj)
    q = rb.mj_to_pin_q(mj.key("stand").qpos.copy())
    for name, value in (("left_hip_pitch", -1.5), ("left_knee", 2.3), ("left_hip_roll", -0.1)):
        q[model.joints[model.getJointId(name)].idx_q] = value
    rng = np.random.default_rng(2)
    v = np.zeros(model.nv)
    v[6:] = rng.normal(scale=0.3, size=model.nv - 6)
    qdd = np.zeros(model.nv)
    qdd[6:] = rng.normal(scale=2.0, size=model.nv - 6)
    data = model.createData()
    pin.computeAllTerms(model, data, q, v)
    pin.updateFramePlacements(model, data)
    (pair,) = lc.closest_pairs(data, v, "left")
    lifted, stance = _leg_geoms(mj, "left", HIP_LINKS), _leg_geoms(mj, "right", 0)

    def distance(qq):
        md.qpos[:] = rb.pin_to_mj_q(qq)
        mujoco.mj_kinematics(mj, md)
        return min(mujoco.mj_geomDistance(mj, md, a, b, 1.0, None) for a in lifted for b in stance)

    h = 1e-4
    ds = [distance(pin.integrate(model, q, v * t + 0.5 * qdd * t * t)) for t in (-h, 0.0, h)]
    assert 0.0 < pair.distance_m < 0.1
    assert ds[1] == pytest.approx(pair.distance_m, abs=1e-9)
    assert pair.rate_mps == pytest.approx((ds[2] - ds[0]) / (2 * h), rel=1e-3, abs=1e-5)
    fd_acc = (ds[0] - 2 * ds[1] + ds[2]) / (h * h)
    assert float(pair.row @ qdd) + pair.drift_mps2 == pytest.approx(fd_acc, rel=0.05, abs=0.05)


def test_exact_mode_needs_the_capsules_geoms(models) -> None:
    mj, model = models
    caps = {s: tuple(c._replace(geom=-1) for c in leg_capsules(mj, f"{s}_hip_yaw_link")) for s in rb.SIDES}
    with pytest.raises(ValueError, match="geom"):
        LegClearance(model, caps, geom_model=mj)


def test_the_legs_collide_in_the_model(models) -> None:
    """Left and right leg geoms make contacts when they overlap (they passed through each other before)."""
    mj, _ = models
    md = mujoco.MjData(mj)
    md.qpos[:] = mj.key("stand").qpos
    md.qpos[2] += 0.5  # off the floor
    md.qpos[mj.joint("left_hip_roll").qposadr[0]] = -0.4  # the left leg swung into the right one
    mujoco.mj_forward(mj, md)
    left = {g for g in range(mj.ngeom) if mj.body(mj.geom_bodyid[g]).name.startswith("left_")}
    right = {g for g in range(mj.ngeom) if mj.body(mj.geom_bodyid[g]).name.startswith("right_")}
    pairs = {tuple(c.geom) for c in md.contact[: md.ncon]}
    assert any((a in left and b in right) or (a in right and b in left) for a, b in pairs)


@pytest.mark.slow
def test_sideways_push_towards_the_lifted_leg_keeps_the_legs_apart(monkeypatch) -> None:
    """On the rock (right foot), 250 N for 0.05 s towards the lifted left leg: recovered, and the two legs
    never touch (no MuJoCo contact between them in any physics step)."""
    import surena_sim.plants.mujoco as pm
    from surena_sim.runner import run

    touching = []
    original = pm.MujocoPlant.step

    def step(self, command, pushes):
        out = original(self, command, pushes)
        m, d = self.model, self.data
        for c in d.contact[: d.ncon]:
            names = {m.body(m.geom_bodyid[g]).name.split("_")[0] for g in c.geom}
            if names == {"left", "right"}:
                touching.append(self._time)
        return out

    monkeypatch.setattr(pm.MujocoPlant, "step", step)
    result = run(
        "paper-rock",
        overrides=[
            "push=[{start=0.5, duration=0.05, force=[0.0, 250.0, 0.0]}]",
            "duration=5.55",
            'estimator.name="ground_truth"',
        ],
        write_outputs=False,
    )
    assert result.recovered, result.summary["failure"]
    assert result.summary["max_torso_tilt_rad"] > 0.5  # the hip strategy did lean the upper body
    assert not touching, f"legs touched at t = {touching[:3]} s"
