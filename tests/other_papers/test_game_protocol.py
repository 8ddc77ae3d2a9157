"""The game nodes' protocol without ROS (ptz_control.other_papers.game_protocol): players exchanging
proposals by direct calls reach the centralised game's equilibrium; camera order, round timeouts,
convergence and pre-emption on a clock passed in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from ptz_control.model import Occluders, ROIEstimate
from ptz_control.other_papers.game_protocol import GameProtocol, Proposal, nearest_candidate, play_in_process
from ptz_control.other_papers.potential_game import (
    GameConfig,
    PotentialGamePolicy,
    ViewAngleMemory,
    build_game,
)
from ptz_control.policy import Site
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario

IDS = ["a", "b", "c"]
HOME = {c: np.array([0.0, 0.0, 1.0]) for c in IDS}


@dataclass
class _Terms:
    candidates: np.ndarray


class _StepGame:
    """Each camera moves one candidate up per turn until ``stop`` (candidate k = pan 0.1 k)."""

    def __init__(self, stop: int = 2) -> None:
        self.terms = [_Terms(np.array([[0.1 * k, 0.0, 1.0] for k in range(5)])) for _ in IDS]
        self.stop = stop
        self.calls: list[tuple[int, list[int]]] = []

    def best_response(self, i: int, choice: list[int]) -> int:
        self.calls.append((i, list(choice)))
        return min(choice[i] + 1, self.stop)


def _players(max_rounds=10, timeout_s=1.0):
    return {c: GameProtocol(IDS, c, HOME, max_rounds, timeout_s) for c in IDS}


def _deliver(players, props, now_s):
    """Deliver proposals to every other player until none are left; -> finished outcomes by camera."""
    done, queue = {}, list(props)
    while queue:
        p = queue.pop(0)
        for cid, pl in players.items():
            if cid != p.camera_id:
                acts = pl.receive(p, now_s)
                queue += acts.proposals
                for o in acts.finished:
                    done[cid] = o
    return done


def test_players_take_turns_in_camera_order_and_stop_when_a_round_changes_nothing():
    game = _StepGame(stop=2)
    players = _players()
    props = []
    for pl in players.values():
        acts = pl.start_cycle(7, lambda cur: game, 0.0)
        assert [p.round for p in acts.proposals] == [0] and not acts.finished
        props += acts.proposals
    done = _deliver(players, props, 0.0)
    assert set(done) == set(IDS)
    for o in done.values():
        # rounds 1, 2 move every camera one candidate up, round 3 changes nothing
        assert o.converged and o.rounds == 3 and o.cycle == 7
        assert o.choices == [[0, 0, 0], [1, 1, 1], [2, 2, 2], [2, 2, 2]]
    np.testing.assert_allclose(done["b"].setting, [0.2, 0.0, 1.0])
    # in round 1, b sees a's round-1 proposal and c's round-0 one (Gauss-Seidel order)
    assert game.calls[:3] == [(0, [0, 0, 0]), (1, [1, 0, 0]), (2, [1, 1, 0])]


def test_round_bound_ends_the_cycle_unconverged():
    game = _StepGame(stop=4)
    players = _players(max_rounds=2)
    props = [p for pl in players.values() for p in pl.start_cycle(1, lambda cur: game, 0.0).proposals]
    done = _deliver(players, props, 0.0)
    assert all(not o.converged and o.rounds == 2 for o in done.values())


def test_a_player_waits_for_the_ones_before_it_until_the_round_times_out():
    game = _StepGame(stop=1)
    players = _players(timeout_s=1.0)
    props = [p for pl in players.values() for p in pl.start_cycle(1, lambda cur: game, 0.0).proposals]
    b = players["b"]
    for p in props:  # b gets every round-0 proposal: game built, round 1; but a never answers
        if p.camera_id != "b":
            assert b.receive(p, 0.2).proposals == []
    assert b.game is game and b.round == 1
    assert b.step(1.1).proposals == []  # round 1 started at 0.2: still waiting for a
    acts = b.step(1.3)
    assert [(p.round, p.camera_id) for p in acts.proposals] == [(1, "b")]
    assert game.calls[-1] == (1, [0, 0, 0])  # a's latest is its round-0 proposal
    # the round is over its time too, so it ends (b changed: not converged) and round 2 waits for a anew
    assert not acts.finished and b.round == 2 and b.step(2.2).proposals == []


def test_round_zero_times_out_to_the_last_known_settings():
    seen = []
    pl = GameProtocol(IDS, "a", HOME, 10, 0.5)
    pl.receive(Proposal(99, 0, "c", np.array([0.3, 0.0, 2.0])), 0.0)  # another cycle's round 0: known
    pl.start_cycle(1, lambda cur: seen.append(cur.copy()) or _StepGame(), 0.0)
    assert pl.step(0.4).proposals == [] and not seen
    acts = pl.step(0.6)
    np.testing.assert_allclose(seen[0], [[0, 0, 1], [0, 0, 1], [0.3, 0.0, 2.0]])
    assert [p.round for p in acts.proposals] == [1]  # a is first: it proposes at once


def test_a_new_cycle_pre_empts_an_unfinished_one():
    pl = GameProtocol(IDS, "a", HOME, 10, 0.5)
    pl.start_cycle(1, lambda cur: _StepGame(), 0.0)
    acts = pl.start_cycle(2, lambda cur: _StepGame(), 0.1)
    assert len(acts.finished) == 1
    o = acts.finished[0]
    assert o.cycle == 1 and not o.converged and o.rounds == 0 and o.game is None
    np.testing.assert_allclose(o.setting, HOME["a"])
    assert [(p.cycle, p.round) for p in acts.proposals] == [(2, 0)] and pl.cycle == 2


def test_malformed_and_foreign_proposals():
    pl = GameProtocol(IDS, "a", HOME, 10, 0.5)
    pl.start_cycle(1, lambda cur: _StepGame(), 0.0)
    assert pl.receive(Proposal(1, 0, "zz", np.zeros(3)), 0.0).rejection[0] == "unknown_camera"
    assert pl.receive(Proposal(1, 0, "b", np.array([np.nan, 0, 1])), 0.0).rejection[0] == "bad_proposal"
    assert pl.receive(Proposal(5, 1, "b", np.array([0.1, 0, 1])), 0.0).rejection is None  # other cycle
    np.testing.assert_allclose(pl.latest("b", 0), HOME["b"])


def test_nearest_candidate_maps_a_proposal_to_the_first_closest():
    cands = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.0, 0.0, 1.0]])
    assert nearest_candidate(cands, [0.49, 0.0, 1.0]) == 1 and nearest_candidate(cands, [0, 0, 1]) == 0


@pytest.fixture(scope="module")
def exercise():
    return load_scenario("exercise")


@pytest.mark.parametrize("t_s", [20.0, 45.0])
def test_players_in_process_reach_the_centralised_equilibrium(exercise, t_s):
    s = exercise
    cams = [c.model for c in s.cameras]
    ids, pos, vel = s.target_states(t_s)
    P = MotionModel("PV", q=1.0).initial_covariance(np.eye(3) * 0.25)
    rois = [ROIEstimate(i, np.r_[p, v], P) for i, p, v in zip(ids, pos, vel, strict=True)]
    current = np.array([c.initial_ptz for c in s.cameras], float)
    cfg = GameConfig(max_rounds=10)
    game = build_game(cams, rois, cfg, 1.0, current, None, s.static_occluders)
    choice, values, converged = game.best_response_rounds([0] * len(cams))
    built = []
    out = play_in_process(s.camera_ids, current, lambda cur: built.append(cur) or game, cfg.max_rounds)
    assert len(built) == len(cams) and all(np.array_equal(b, current) for b in built)
    for j, o in enumerate(out):
        np.testing.assert_array_equal(o.setting, game.terms[j].candidates[choice[j]])
        assert o.converged == converged and o.rounds == len(values) - 1
    assert [game.value(c) for c in out[0].choices] == values
    # the policy plays the same protocol: the same settings and the potential after each round
    pol = PotentialGamePolicy(site=Site(cams, Occluders.from_boxes(s.occluders), s.extent_m), game=cfg)
    settings, value = pol.decide(t_s, rois, current)
    np.testing.assert_array_equal(settings, [game.terms[j].candidates[a] for j, a in enumerate(choice)])
    assert value == values[-1] and pol.last_values == values
    # ... and remembers the view angles of the equilibrium's images (theta^{j_p} of Eq. 10), as game nodes do
    memory = ViewAngleMemory(cams, cfg)
    memory.record(game, choice, rois)
    assert memory.best_angle_rad and pol.view_angles.best_angle_rad == memory.best_angle_rad
