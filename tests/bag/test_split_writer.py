"""SplitBagWriter under interruption: an exception raised at any line of the writer (as a Ctrl-C's
KeyboardInterrupt could be) never yields a bag with a split that lacks a declared topic, nor loses a
message whose write had returned."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import pytest
from bagdata import payloads
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter

import ptz_bag.recording as recording
from ptz_bag import SplitBagWriter, open_bag

STRING_DEF = "string data\n"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
RECORDING_PY = recording.__file__


def cdr_string(s: str) -> bytes:
    b = s.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(b).to_bytes(4, "little") + b


def split_topics(path: Path) -> list[set[str]]:
    """Channel topics of each storage file of the bag, in file order."""
    out = []
    for f in open_bag(path).files:
        with open(f, "rb") as fh:
            summary = make_reader(fh).get_summary()
        out.append({c.topic for c in summary.channels.values()})
    return out


class Interrupter:
    """A trace function that raises KeyboardInterrupt the first time line `lineno` of recording.py runs.

    With lineno=None it only notes the lines run (to find every place an interruption can land).
    """

    def __init__(self, lineno: int | None) -> None:
        self.lineno = lineno
        self.seen: list[int] = []
        self.fired = False

    def __call__(self, frame, event, arg):
        if frame.f_code.co_filename != RECORDING_PY:
            return None  # mcap, yaml, os: not traced (one of their calls is one step)
        if event == "line" and not self.fired:
            self.seen.append(frame.f_lineno)
            if frame.f_lineno == self.lineno:
                self.fired = True
                raise KeyboardInterrupt
        return self

    def __enter__(self):
        sys.settrace(self)
        return self

    def __exit__(self, *exc):
        sys.settrace(None)
        return False


class Session:
    """Topics declared early and late, messages on both, splits by size; notes what returned."""

    def __init__(self, path: Path) -> None:
        self.w = SplitBagWriter(path, max_bytes=60)  # a new split every second message
        self.declared: list[str] = []  # topics whose add_topic returned
        self.written: dict[str, list[bytes]] = {}  # payloads whose write returned, per topic
        self.pending: bytes | None = None  # payload of a write that has not returned
        self.closing = False  # close() was called
        self._i = 0

    def add(self, topic: str) -> None:
        self.w.add_topic(topic, "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
        self.declared.append(topic)
        self.written[topic] = []

    def write(self, topic: str) -> None:
        self._i += 1
        d = cdr_string(f"{topic} {self._i}")
        self.pending = d
        self.w.write(topic, 1_000 + self._i, d)
        self.pending = None
        self.written[topic].append(d)

    def run(self) -> None:
        self.record()
        self.closing = True
        self.w.close()

    def record(self) -> None:
        self.add("/a")
        self.write("/a")
        self.write("/a")
        self.add("/b")  # declared while split 0 is open
        self.write("/a")  # split 1
        self.write("/b")


def lines_run(tmp_path: Path) -> tuple[list[int], list[int]]:
    """The distinct lines of recording.py an uninterrupted session runs (after construction): while
    recording, and first run in close()."""
    s = Session(tmp_path / "probe")
    with Interrupter(None) as rec:
        s.record()
    with Interrupter(None) as fin:
        s.w.close()
    return sorted(set(rec.seen)), sorted(set(fin.seen) - set(rec.seen))


def test_session_without_interruption_has_all_topics_in_every_split(tmp_path):
    s = Session(tmp_path / "bag")
    s.run()
    tops = split_topics(tmp_path / "bag")
    assert tops == [{"/a", "/b"}] * 2  # /b was declared while split 0 was open: added to it
    b = open_bag(tmp_path / "bag")
    assert not b.problems and b.message_count == 4


def check_bag(s: Session, path: Path, where: str, declared_at_interruption: list[str],
              interrupted: bytes | None) -> None:
    b = open_bag(path)
    assert not b.problems, (where, b.problems)
    assert not [p for p in path.iterdir() if p.name.startswith(".")], where  # every file by its final name
    splits = split_topics(path)
    for i, topics in enumerate(splits):
        assert topics >= set(declared_at_interruption), (where, i, topics, declared_at_interruption)
    assert splits[-1] >= set(s.declared), (where, splits[-1], s.declared)  # incl. topics added later
    for topic, written in s.written.items():
        got = payloads(b, topic)
        # every write that returned is in the bag, in order; the interrupted one may be there too
        assert [d for d in got if d != interrupted] == written, (where, topic)
        assert got.count(interrupted) <= 1, where


@pytest.mark.parametrize("then", ["close", "continue"])
def test_interruption_at_any_line_never_yields_a_split_without_declared_topics(tmp_path, then):
    """KeyboardInterrupt at the first run of each line of the writer, then (as the node does after a
    Ctrl-C) close, or go on recording (a new topic, a message on each) and close."""
    recording, closing = lines_run(tmp_path)
    assert len(recording) > 40 and len(closing) >= 8
    # (going on after an interruption inside close() is the same as closing again)
    for lineno in recording + (closing if then == "close" else []):
        where = f"line {lineno} of recording.py"
        s = Session(tmp_path / f"{then}_{lineno}")
        with Interrupter(lineno) as it, contextlib.suppress(KeyboardInterrupt):
            s.run()
        assert it.fired, where
        declared_at_interruption, interrupted = list(s.declared), s.pending
        if then == "continue" and not s.closing:
            s.add("/c")
            for topic in list(s.declared):
                s.write(topic)
        s.w.close()
        check_bag(s, s.w.path, where, declared_at_interruption, interrupted)


def test_interrupted_split_open_is_started_again(tmp_path, monkeypatch):
    """The CI failure: KeyboardInterrupt inside a split's open, right after its file was created
    (channels not registered yet). An interruption of a split's channel registrations leaves no
    half-set-up split behind: the next write starts the split again (its file rewritten)."""
    w = SplitBagWriter(tmp_path / "bag", max_bytes=1)  # every message starts a new split
    w.add_topic("/proc/chat", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    w.write("/proc/chat", 1, cdr_string("0"))
    real = McapWriter.register_channel

    def interrupted(self, *a, **k):
        monkeypatch.setattr(McapWriter, "register_channel", real)  # once
        raise KeyboardInterrupt

    monkeypatch.setattr(McapWriter, "register_channel", interrupted)
    with pytest.raises(KeyboardInterrupt):
        w.write("/proc/chat", 2, cdr_string("1"))  # split 1 opens, its add is interrupted
    assert w.split_index == 0  # the half-made split 1 was never made current
    w.write("/proc/chat", 3, cdr_string("2"))
    w.close()
    assert split_topics(tmp_path / "bag") == [{"/proc/chat"}] * 2
    b = open_bag(tmp_path / "bag")
    assert payloads(b) == [cdr_string("0"), cdr_string("2")] and not b.problems
