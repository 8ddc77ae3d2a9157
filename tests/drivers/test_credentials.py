"""Credentials: from the environment or an owner-only file; refused when others may read the file; never
shown (acceptance 5's unit half; tests/drivers/test_driver_node.py checks logs, diagnostics and the
process list)."""

from __future__ import annotations

import os

import pytest

from ptz_drivers.credentials import CredentialsError, load_credentials


def test_from_the_environment_per_camera_then_shared():
    env = {"PTZ_CAM_1_USER": "op", "PTZ_CAM_1_PASSWORD": "pw1", "PTZ_CAMERA_USER": "all",
           "PTZ_CAMERA_PASSWORD": "pw"}
    c = load_credentials("cam-1", env=env)
    assert c is not None and (c.user, c.password) == ("op", "pw1")
    c2 = load_credentials("cam2", env=env)
    assert c2 is not None and (c2.user, c2.password) == ("all", "pw")
    assert load_credentials("cam2", env={}) is None
    with pytest.raises(CredentialsError, match="set together"):
        load_credentials("cam2", env={"PTZ_CAMERA_USER": "x"})


def test_never_shown():
    c = load_credentials("c", env={"PTZ_C_USER": "u", "PTZ_C_PASSWORD": "hunter2"})
    assert c is not None and "hunter2" not in repr(c) and "hunter2" not in str(c)


def test_from_an_owner_only_file(tmp_path):
    f = tmp_path / "creds.yaml"
    f.write_text("cam1: {user: admin, password: s3cret}\ndefault: {user: d, password: dd}\n")
    os.chmod(f, 0o600)
    c = load_credentials("cam1", str(f), env={})
    assert c is not None and (c.user, c.password) == ("admin", "s3cret")
    d = load_credentials("other", str(f), env={})
    assert d is not None and d.user == "d"


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660])
def test_a_file_others_may_read_is_refused(tmp_path, mode):
    f = tmp_path / "creds.yaml"
    f.write_text("cam1: {user: admin, password: s3cret}\n")
    os.chmod(f, mode)
    with pytest.raises(CredentialsError, match="chmod 600") as err:
        load_credentials("cam1", str(f), env={})
    assert "s3cret" not in str(err.value)


def test_a_bad_file_says_why_without_the_secret(tmp_path):
    f = tmp_path / "creds.yaml"
    f.write_text("cam1: {user: admin}\n")
    os.chmod(f, 0o600)
    with pytest.raises(CredentialsError, match="needs user and password"):
        load_credentials("cam1", str(f), env={})
    with pytest.raises(CredentialsError, match="no entry"):
        load_credentials("cam9", str(f), env={})
    with pytest.raises(CredentialsError, match="credentials file"):
        load_credentials("cam1", str(tmp_path / "missing.yaml"), env={})
