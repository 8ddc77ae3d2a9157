"""The test harness itself (tests/ptz_testing.py, tests/conftest.py): it stops its executor before it
destroys nodes, and an exception no thread handled fails the test in which it happened (issue 15: three
hidden InvalidHandle thread exceptions in a full run)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

from std_msgs.msg import String

from ptz_testing import REPO_ROOT, RosHarness


def test_shutdown_stops_the_executor_before_destroying_busy_nodes(tmp_path):
    ros = RosHarness(tmp_path)
    try:
        calls: list[int] = []
        for i in range(8):  # busy nodes: a timer whose callback takes 5 ms and then publishes
            node = ros.make_node(f"busy_{i}")
            pub = node.create_publisher(String, "chatter", 10)
            node.create_subscription(String, "chatter", lambda m: calls.append(1), 10)

            def tick(p=pub) -> None:
                time.sleep(0.005)  # a node destroyed meanwhile made this publish raise InvalidHandle
                p.publish(String(data="x"))

            node.create_timer(0.001, tick)
        ros.wait_until(lambda: len(calls) > 50, 30.0, "the nodes to be busy")
    finally:
        ros.shutdown()
    assert not ros._thread.is_alive()
    assert ros._nodes == []
    # an unhandled thread exception would have failed this test (conftest)


def test_an_unhandled_thread_exception_fails_its_test(tmp_path):
    (tmp_path / "test_thread.py").write_text(textwrap.dedent("""
        import threading

        def test_ok():
            pass

        def test_raises_in_a_thread():
            t = threading.Thread(target=lambda: 1 / 0)
            t.start()
            t.join()
    """))
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "conftest", "-q", "-p", "no:cacheprovider",
         str(tmp_path / "test_thread.py")],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT / "tests"),
                                                            os.environ.get("PYTHONPATH", "")])})
    assert out.returncode == 1, out.stdout + out.stderr
    assert "1 passed" in out.stdout and "1 failed" in out.stdout, out.stdout
    assert "ZeroDivisionError" in out.stdout
