"""Deliberately failing test (issue 2, acceptance 5): shows `.ci/run` exits non-zero when a test
fails. Committed once and reverted in the next commit."""


def test_ci_fails_when_a_test_fails():
    assert 1 + 1 == 3, "deliberate failure: .ci/run must exit non-zero"
