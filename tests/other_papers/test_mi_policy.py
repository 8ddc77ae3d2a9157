"""Mutual-information control (Sommerlade & Reid 2010): round-robin attention
(Fig. 4a) and the zeta trade-off between detection latency and resolution (Fig. 4b)."""

from __future__ import annotations

import itertools

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_control.other_papers.mi import DetectorModel, MiPolicy, existence_probability, joint_gain
from ptz_control.policy import Site
from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel


def _update(cam, P, pos, setting, sigma_px=1.0):
    """Covariance-only ground-plane update of every target in view (the tracker's role in the loop)."""
    inf = cam.in_frustum(pos, *setting)
    J = cam.jacobian(pos, *setting)
    for j in np.nonzero(inf)[0]:
        H = np.zeros((2, 6))
        H[:, :2] = J[j][:, :2]
        P[j] = kalman.update_covariance(P[j], H, np.eye(2) * sigma_px**2)
    return inf


def _ground_cov(mm, n):
    P = np.stack([mm.initial_covariance(np.eye(3) * 0.1)] * n)
    P[:, 2, 2] = P[:, 5, 5] = 1e-4
    return P


def test_birth_death_prior_and_detector_model():
    p = existence_probability(np.array([0.0, 1.0, 0.75]), np.array([0.0, 1e9, 10.0]), 0.05)
    assert p[0] == 0.0 and abs(p[1] - 0.5) < 1e-12 and 0.5 < p[2] < 0.75
    det = DetectorModel()
    tp, fp = det.rates(np.array([10.0, det.favoured_height_px, 2000.0]))
    assert tp[1] > tp[0] and tp[1] > tp[2] and fp[2] > fp[1]
    # Eq. 4-5: a second look adds information, but less than the first (diminishing returns)
    pe = np.array([0.5])
    first = joint_gain(pe, np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]]), tp[1:2], fp[1:2])
    a1 = np.array([[tp[1], 1 - tp[1]]])
    a0 = np.array([[fp[1], 1 - fp[1]]])
    second = joint_gain(pe, a1, a0, tp[1:2], fp[1:2])
    assert first[0] > second[0] > 0.0
    assert abs(first[0] - det.mutual_information(pe, np.array([det.favoured_height_px]))[0]) < 1e-12


def test_round_robin_attention_over_three_static_targets():
    """Fig. 4a: static targets in one view get the close-up in turn (the target observed last has the
    least to give)."""
    cam = PtzCamera("cam1", np.array([0.0, 0.0, 4.0]))
    targets = np.array([[15.0, -5.0, 0.9], [15.0, 0.0, 0.9], [15.0, 5.0, 0.9]])
    assert cam.in_frustum(targets, *cam.look_at(targets.mean(axis=0)), 1.0).all()
    q = 1e-4  # static targets: small process noise, the filters are near steady state
    policy = MiPolicy(site=Site([cam], extent_m=(0, 20, -10, 10)), zeta=1.0, q=q, look_spacing_m=100.0)
    mm = MotionModel("PV", q=q)
    P = _ground_cov(mm, 3)
    F, Q = mm.F(1.0), mm.Q(1.0)
    attended = []
    for it in range(24):
        rois = [ROIEstimate(f"t{j}", np.r_[targets[j], 0, 0, 0], P[j]) for j in range(3)]
        settings, _ = policy.decide(float(it), rois, np.zeros((1, 3)))
        _, P = kalman.predict(np.zeros((3, 6)), P, F, Q)
        inf = _update(cam, P, targets, settings[0])
        attended.append(int(np.nonzero(inf)[0][0]) if inf.sum() == 1 else -1)
    late = attended[6:]
    # after the start-up, every cycle is a close-up of a single target ...
    assert all(a >= 0 for a in late), attended
    # ... never the same one twice in a row, and each target in every window of three cycles
    assert all(a != b for a, b in itertools.pairwise(late)), attended
    for k in range(len(late) - 2):
        assert set(late[k : k + 3]) == {0, 1, 2}, attended


def _closed_loop(zeta: float, seed: int, n_cycles: int = 60):
    """One camera, people appearing over time: -> (mean detection latency s, mean zoom on tracked people)."""
    rng = np.random.default_rng(seed)
    cam = PtzCamera("cam1", np.array([0.0, 0.0, 5.0]), pan_limits_rad=np.radians([-60, 60]))
    extent = (3.0, 27.0, -12.0, 12.0)
    q = 0.05
    policy = MiPolicy(
        site=Site([cam], extent_m=extent),
        zeta=zeta,
        q=q,
        look_spacing_m=6.0,
        birth_rate_hz=0.05,
        zoom_levels=(1.0, 2.0, 4.0),
    )
    mm = MotionModel("PV", q=q)
    F, Q = mm.F(1.0), mm.Q(1.0)
    n_t = 6
    appear = np.sort(rng.uniform(0, n_cycles * 0.6, n_t))
    start = np.c_[rng.uniform(6, 24, n_t), rng.uniform(-10, 10, n_t), np.full(n_t, 0.9)]
    vel = np.c_[rng.normal(0, 0.2, (n_t, 2)), np.zeros(n_t)]
    detected_at = np.full(n_t, np.nan)
    P = _ground_cov(mm, n_t)
    zooms = []
    det = policy.detector
    for it in range(n_cycles):
        t = float(it)
        pos = start + vel * np.maximum(t - appear, 0)[:, None]
        present = appear <= t
        tracked = present & np.isfinite(detected_at)
        rois = [ROIEstimate(f"p{j}", np.r_[pos[j], vel[j]], P[j]) for j in np.nonzero(tracked)[0]]
        settings, _ = policy.decide(t, rois, np.zeros((1, 3)))
        s = settings[0]
        _, P = kalman.predict(np.zeros((n_t, 6)), P, F, Q)
        inf = _update(cam, P, pos, s) & present
        for j in np.nonzero(tracked)[0]:
            zooms.append(s[2] if inf[j] else 0.0)
        h_px = cam.focal_px(s[2]) * 1.8 / np.linalg.norm(pos - cam.position_m, axis=-1)
        tp, _ = det.rates(h_px)
        newly = inf & ~tracked & (rng.random(n_t) < tp)
        detected_at[newly] = t
        if newly.any():
            P[newly] = _ground_cov(mm, int(newly.sum()))
    latency = np.where(np.isfinite(detected_at), detected_at, n_cycles) - appear
    return float(latency.mean()), float(np.mean(zooms)) if zooms else 0.0


def test_zeta_trades_detection_latency_against_resolution():
    """Fig. 4b: small zeta (exploration) detects new people sooner; large zeta (tracking) images them
    at higher resolution."""
    lat = {}
    res = {}
    for zeta in (0.1, 0.9):
        runs = [_closed_loop(zeta, seed) for seed in range(3)]
        lat[zeta] = np.mean([r[0] for r in runs])
        res[zeta] = np.mean([r[1] for r in runs])
    assert lat[0.1] < lat[0.9], (lat, res)
    assert res[0.1] < res[0.9], (lat, res)


def test_sequential_coordination_spreads_cameras_independent_does_not():
    """Two co-located cameras over an empty scene: greedy coordination explores two places, the
    independent variant (each camera alone) picks the same view twice."""
    cams = [PtzCamera("a", np.array([0.0, 0.0, 5.0])), PtzCamera("b", np.array([0.0, 0.01, 5.0]))]
    site = Site(cams, extent_m=(2, 30, -14, 14))
    seq = MiPolicy(site=site, zeta=0.0, look_spacing_m=6.0)
    ind = MiPolicy(site=site, zeta=0.0, look_spacing_m=6.0, coordination="independent")
    s_seq, _ = seq.decide(0.0, [], np.zeros((2, 3)))
    s_ind, _ = ind.decide(0.0, [], np.zeros((2, 3)))
    assert np.allclose(s_ind[0], s_ind[1], atol=0.01)
    assert np.max(np.abs(s_seq[0] - s_seq[1])) > 0.1
