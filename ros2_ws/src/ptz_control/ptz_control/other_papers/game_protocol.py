"""ROS-free protocol of one camera's player in the distributed potential game (Ding et al., Algorithm 1).

One player per camera, no central planner; players exchange ``Proposal`` values (the game node over
/game/proposals, ``play_in_process`` by direct calls).  A cycle is keyed by an integer (the game
node: its TrackArray stamp, ns).  Round 0: each player proposes its current setting.  When every
round-0 proposal is in (or ``round_timeout_s`` passed) each player builds the same game from them
(the caller's builder, ptz_control.other_papers.potential_game.build_game).  Rounds r >= 1: players act in the
order of ``camera_ids``; a player's turn comes when the players before it have proposed for round r
(or the round timed out); it best-responds to the latest proposals (round r for the players before
it, r - 1 for the others, each mapped to the game's nearest candidate) and proposes.  A round in which
no setting changed ends the cycle (converged); so does ``max_rounds``; a new cycle pre-empts an
unfinished one (not converged).  Time is the caller's clock, passed in (s): the protocol reads none.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

SETTING_TOLERANCE = 1e-9  # a proposal this close (rad, zoom) to the previous one is no change
NEAREST_SCALE = np.array([0.01, 0.01, 0.1])  # pan rad, tilt rad, zoom: distance units of nearest_candidate


class CandidateTerms(Protocol):
    """A player's candidate settings (A, 3) in a game."""

    candidates: np.ndarray


class Game(Protocol):
    """What the protocol needs of a cycle's game (ptz_control.other_papers.potential_game.GameState)."""

    @property
    def terms(self) -> Sequence[CandidateTerms]: ...  # read-only: a game's own list type is fine

    def best_response(self, i: int, choice: Sequence[int]) -> int: ...


GameBuilder = Callable[[np.ndarray], Game]  # current settings (C, 3) -> the cycle's game


@dataclass(frozen=True)
class Proposal:
    """One player's proposed setting (pan_rad, tilt_rad, zoom) for a round of a cycle."""

    cycle: int
    round: int
    camera_id: str
    setting: np.ndarray


@dataclass(frozen=True)
class CycleOutcome:
    """A finished cycle of one player: its setting to command and how the cycle went."""

    cycle: int
    setting: np.ndarray  # (3,) this player's camera
    rounds: int  # the last round played (0: pre-empted before the game was built)
    converged: bool
    game: Game | None  # None when pre-empted before round 0 completed
    choices: list[list[int]] = field(default_factory=list)  # per round 0..rounds, every camera's candidate


@dataclass
class Actions:
    """What the caller must do after an input: send these proposals, act on finished cycles."""

    proposals: list[Proposal] = field(default_factory=list)
    finished: list[CycleOutcome] = field(default_factory=list)
    rejection: tuple[str, str] | None = None  # (diagnostics key, text) of a refused proposal


def _no_game(current: np.ndarray) -> Game:
    raise RuntimeError("no cycle is being played")


def nearest_candidate(cands: np.ndarray, setting: np.ndarray) -> int:
    """Index of the candidate closest to a setting (the current one is candidate 0 when given)."""
    d = np.abs(cands - np.asarray(setting, float)[None]) / NEAREST_SCALE
    return int(np.argmin(d.max(axis=-1)))


class GameProtocol:
    """One camera's player (module doc): feed it cycles, proposals and clock readings."""

    def __init__(self, camera_ids: Sequence[str], camera_id: str, initial: Mapping[str, np.ndarray],
                 max_rounds: int, round_timeout_s: float) -> None:
        self.ids = list(camera_ids)
        if camera_id not in self.ids:
            raise ValueError(f"camera_id '{camera_id}' is not one of {self.ids}")
        self.camera_id = camera_id
        self.me = self.ids.index(camera_id)
        self.max_rounds = int(max_rounds)
        self.round_timeout_s = float(round_timeout_s)
        self.known = {c: np.asarray(initial[c], float) for c in self.ids}  # latest setting of every camera
        self.cycle: int | None = None  # the cycle being played, None between cycles
        self._cycle = 0  # the last cycle started
        self.round = 0
        self.game: Game | None = None
        self._build: GameBuilder = _no_game
        self._props: dict[tuple[int, str], np.ndarray] = {}
        self._round_started_s = 0.0

    # -- inputs ----------------------------------------------------------------------------------
    def start_cycle(self, cycle: int, build: GameBuilder, now_s: float) -> Actions:
        """A new cycle (pre-empting an unfinished one): propose the current setting for round 0."""
        out = Actions()
        if self.cycle is not None:
            out.finished.append(self._finish(converged=False))
        self.cycle = self._cycle = int(cycle)
        self._build, self.game = build, None
        self._props = {}
        self.round = 0
        self._round_started_s = now_s
        out.proposals.append(self._propose(0, self.known[self.camera_id]))
        self._advance(now_s, out)
        return out

    def receive(self, p: Proposal, now_s: float) -> Actions:
        """Another player's (or this one's echoed) proposal."""
        out = Actions()
        s = np.asarray(p.setting, float)
        if p.camera_id not in self.ids:
            out.rejection = ("unknown_camera", p.camera_id)
            return out
        if s.shape != (3,) or not np.all(np.isfinite(s)):
            out.rejection = ("bad_proposal", "non-finite setting")
            return out
        if self.cycle is None or p.cycle != self.cycle:
            if p.round == 0:
                self.known[p.camera_id] = s  # another cycle's current setting: the latest known
            return out
        self._props[(int(p.round), p.camera_id)] = s
        self._advance(now_s, out)
        return out

    def step(self, now_s: float) -> Actions:
        """A clock reading: go on where a round timed out."""
        out = Actions()
        self._advance(now_s, out)
        return out

    # -- the protocol ----------------------------------------------------------------------------
    def latest(self, cid: str, upto: int) -> np.ndarray:
        """Camera ``cid``'s newest proposal of rounds <= ``upto`` this cycle, else its last known setting."""
        for r in range(upto, -1, -1):
            if (r, cid) in self._props:
                return self._props[(r, cid)]
        return self.known[cid]

    def _timed_out(self, now_s: float) -> bool:
        return now_s - self._round_started_s > self.round_timeout_s

    def _choice(self, game: Game, upto: Sequence[int]) -> list[int]:
        """Every camera's latest proposal (of rounds <= upto[j]) as its nearest candidate index."""
        return [nearest_candidate(game.terms[j].candidates, self.latest(c, upto[j]))
                for j, c in enumerate(self.ids)]

    def _propose(self, rnd: int, setting: np.ndarray) -> Proposal:
        s = np.asarray(setting, float)
        self._props[(rnd, self.camera_id)] = s
        return Proposal(self._cycle, rnd, self.camera_id, s)

    def _advance(self, now_s: float, out: Actions) -> None:
        """Take every step the proposals in and the clock allow."""
        while self.cycle is not None and self._advance_once(now_s, out):
            pass

    def _advance_once(self, now_s: float, out: Actions) -> bool:
        """One step of the protocol (build the game, propose, end a round); False when it must wait."""
        if self.game is None:
            if not (all((0, c) in self._props for c in self.ids) or self._timed_out(now_s)):
                return False
            current = np.array([self.latest(c, 0) for c in self.ids])
            for c, s in zip(self.ids, current, strict=True):
                self.known[c] = s
            self.game = self._build(current)
            self.round = 1
            self._round_started_s = now_s
            return True
        r = self.round
        mine = (r, self.camera_id) in self._props
        before = self.ids[: self.me]
        if not mine and (all((r, c) in self._props for c in before) or self._timed_out(now_s)):
            choice = self._choice(self.game, [r if j < self.me else r - 1 for j in range(len(self.ids))])
            b = self.game.best_response(self.me, choice)
            out.proposals.append(self._propose(r, self.game.terms[self.me].candidates[b]))
            return True
        if not (all((r, c) in self._props for c in self.ids) or (mine and self._timed_out(now_s))):
            return False
        changed = any(np.any(np.abs(self.latest(c, r) - self.latest(c, r - 1)) > SETTING_TOLERANCE)
                      for c in self.ids)
        if not changed or r >= self.max_rounds:
            out.finished.append(self._finish(converged=not changed))
        else:
            self.round += 1
            self._round_started_s = now_s
        return True

    def _finish(self, converged: bool) -> CycleOutcome:
        r = self.round
        for c in self.ids:
            self.known[c] = self.latest(c, r)
        game = self.game
        choices = [] if game is None else [self._choice(game, [k] * len(self.ids)) for k in range(r + 1)]
        self.cycle, self._build = None, _no_game
        return CycleOutcome(self._cycle, self.latest(self.camera_id, r), r, converged, game, choices)


def play_in_process(camera_ids: Sequence[str], current: np.ndarray, build: GameBuilder, max_rounds: int,
                    cycle: int = 0) -> list[CycleOutcome]:
    """One cycle of every camera's player, proposals delivered by direct calls in the order they are
    made (no timeouts: the clock stands still).  ``current`` (C, 3) the cameras' settings; ``build`` is
    called once per player with the same settings.  -> each camera's outcome, in camera order."""
    players = [GameProtocol(camera_ids, cid, dict(zip(camera_ids, current, strict=True)), max_rounds,
                            math.inf) for cid in camera_ids]
    outcomes: dict[str, CycleOutcome] = {}
    queue: deque[Proposal] = deque()

    def take(player: GameProtocol, acts: Actions) -> None:
        queue.extend(acts.proposals)
        for o in acts.finished:
            outcomes[player.camera_id] = o

    for p in players:  # every player is in the cycle before any proposal is delivered
        take(p, p.start_cycle(cycle, build, 0.0))
    while queue:
        prop = queue.popleft()
        for p in players:
            if p.camera_id != prop.camera_id:
                take(p, p.receive(prop, 0.0))
    missing = [c for c in camera_ids if c not in outcomes]
    if missing:
        raise RuntimeError(f"players {missing} did not finish the cycle")
    return [outcomes[c] for c in camera_ids]
