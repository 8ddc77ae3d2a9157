"""Two test processes running at once do not hear each other.

The control run forces both peers into one domain and checks that they then DO hear each other, so
the isolation result cannot come from a channel that never worked.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from ptz_testing import DomainLease

PEER = Path(__file__).with_name("isolation_peer.py")


def _run_pair(listen_s: float, forced_domain: int | None = None) -> dict[str, tuple[int, set[str]]]:
    extra = [] if forced_domain is None else [str(forced_domain)]
    procs = {t: subprocess.Popen([sys.executable, str(PEER), t, str(listen_s), *extra],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for t in ("alpha", "beta")}
    result = {}
    for token, p in procs.items():
        out, _ = p.communicate(timeout=60)
        assert p.returncode == 0, out
        domain = int(next(line for line in out.splitlines() if line.startswith("DOMAIN ")).split()[1])
        heard_line = next(line for line in out.splitlines() if line.startswith("HEARD"))
        heard = set(filter(None, heard_line[len("HEARD "):].split(",")))
        result[token] = (domain, heard)
    return result


def test_two_test_processes_do_not_hear_each_other():
    result = _run_pair(listen_s=4.0)
    (dom_a, heard_a), (dom_b, heard_b) = result["alpha"], result["beta"]
    assert dom_a != dom_b
    assert heard_a == {"alpha"}, heard_a
    assert heard_b == {"beta"}, heard_b


def test_control_same_domain_does_hear_each_other():
    lease = DomainLease()  # a domain no one else uses, shared by both peers on purpose
    try:
        result = _run_pair(listen_s=4.0, forced_domain=lease.domain_id)
    finally:
        lease.release()
    assert result["alpha"][1] == {"alpha", "beta"}
    assert result["beta"][1] == {"alpha", "beta"}
