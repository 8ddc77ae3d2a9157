"""The potential game (Ding et al.): best-response rounds converge within the
round bound and the global potential V never decreases across rounds."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_control.model import ROIEstimate
from ptz_control.other_papers.potential_game import (
    GameConfig,
    PotentialGamePolicy,
    build_game,
    resolution_coefficient,
    view_angle_coefficient,
)
from ptz_control.policy import PlanningProblem, Site
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario


def _rois(scenario, t_s, sigma_m=0.5):
    ids, pos, vel = scenario.target_states(t_s)
    mm = MotionModel("PV", q=1.0)
    P = mm.initial_covariance(np.eye(3) * sigma_m**2)
    return [ROIEstimate(i, np.r_[p, v], P) for i, p, v in zip(ids, pos, vel, strict=True)]


@pytest.fixture(scope="module")
def exercise():
    s = load_scenario("exercise")
    return s, [c.model for c in s.cameras]


def test_coefficients():
    assert resolution_coefficient(np.array([10.0]), 20, 80)[0] == 0.0
    assert resolution_coefficient(np.array([80.0]), 20, 80)[0] == 1.0
    assert 0 < resolution_coefficient(np.array([50.0]), 20, 80)[0] < 1
    assert resolution_coefficient(np.array([200.0]), 20, 80)[0] == 0.0
    # a new angle closer to the desired (frontal) one than the best previous gains value; farther gains none
    assert view_angle_coefficient(np.array(0.0), np.array(np.pi), 0.0) == 1.0
    assert view_angle_coefficient(np.array(1.0), np.array(0.5), 0.0) == 0.0


def test_local_utility_is_the_potential_difference(exercise):
    s, cams = exercise
    rois = _rois(s, 30.0)
    assert rois
    game = build_game(cams, rois, GameConfig(), 1.0)
    rng = np.random.default_rng(1)
    choice = [int(rng.integers(t.candidates.shape[0])) for t in game.terms]
    for i in range(len(cams)):
        u = game.local_utilities(i, choice)
        for b in rng.integers(0, game.terms[i].candidates.shape[0], 3):
            trial = list(choice)
            trial[i] = int(b)
            assert u[b] == pytest.approx(game.value(trial) - game.value(choice, skip=i), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("t_s", [10.0, 30.0, 60.0])
def test_rounds_converge_and_potential_never_decreases(exercise, t_s):
    s, cams = exercise
    rois = _rois(s, t_s)
    cfg = GameConfig(max_rounds=10)
    game = build_game(cams, rois, cfg, 1.0)
    rng = np.random.default_rng(int(t_s))
    start = [int(rng.integers(t.candidates.shape[0])) for t in game.terms]
    choice, values, converged = game.best_response_rounds(start)
    assert converged, values
    assert len(values) - 1 <= cfg.max_rounds
    assert np.all(np.diff(values) >= -1e-9), values
    # at the end no camera wants to change (a Nash equilibrium of the finite game)
    for i in range(len(cams)):
        assert game.best_response(i, choice) == choice[i]


def test_policy_runs_cycles_on_exercise(exercise):
    s, cams = exercise
    pol = PotentialGamePolicy(site=Site(cams, extent_m=s.extent_m))
    for t in (20.0, 21.0, 22.0):
        res = pol.plan(PlanningProblem(t, cams, _rois(s, t)))
        assert set(res.plans) == {c.camera_id for c in cams}
        assert pol.last_converged and np.all(np.diff(pol.last_values) >= -1e-9)
        for cam in cams:
            st = res.plans[cam.camera_id].steps[0]
            assert cam.within_limits(st.pan_rad, st.tilt_rad, st.zoom)
