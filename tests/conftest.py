"""Shared pytest fixtures and hooks: `ros`, an isolated ROS 2 environment per test (see ptz_testing); an
unhandled exception in any thread fails the test during which it happened."""

from __future__ import annotations

import pytest

from ptz_testing import STUCK_SHUTDOWNS, RosHarness


def pytest_configure(config):
    """pytest reports an exception no thread handled (threading.excepthook) as a warning at the end of
    the phase (setup, call, teardown) in which it happened; as an error, it fails that test."""
    config.addinivalue_line("filterwarnings", "error::pytest.PytestUnhandledThreadExceptionWarning")


@pytest.fixture
def ros(request, tmp_path):
    """A RosHarness with its own ROS domain, localhost discovery and a background executor."""
    harness = RosHarness(tmp_path)
    try:
        yield harness
    finally:
        logs = harness.shutdown()
        rep = getattr(request.node, "rep_call", None)
        if logs and rep is not None and rep.failed:
            print(f"\n===== node output for {request.node.nodeid} =====\n{logs}")


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Keep each phase's report on the item so fixtures can tell whether the test failed."""
    outcome = yield
    rep = outcome.get_result()
    setattr(item, f"rep_{rep.when}", rep)


def pytest_sessionfinish(session, exitstatus):
    session.config._ptz_exitstatus = int(exitstatus)


def pytest_unconfigure(config):
    """After a middleware deadlock left nodes behind (STUCK_SHUTDOWNS), end the process now
    with the session's status: its exit handlers would block on the same lock and hang the run."""
    if STUCK_SHUTDOWNS:
        import os
        import sys

        print(f"ptz tests: {len(STUCK_SHUTDOWNS)} harness shutdown(s) deadlocked in Fast DDS "
              f"({', '.join(STUCK_SHUTDOWNS)}); exiting without the exit handlers",
              file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(getattr(config, "_ptz_exitstatus", 1))
