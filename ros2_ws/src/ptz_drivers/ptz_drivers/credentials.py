"""Camera credentials, from the environment or a file only its owner can read; never from the command line
or a parameter, never shown (``Credentials`` hides the password in repr and str).

File (``credentials_file``): YAML ``{<camera_id>: {user: ..., password: ...}}``, optionally a ``default``
entry; refused when group or others may read it (chmod 600).  Environment: ``PTZ_<CAMERA_ID>_USER`` /
``PTZ_<CAMERA_ID>_PASSWORD`` (the id upper-cased, other characters as ``_``), then ``PTZ_CAMERA_USER`` /
``PTZ_CAMERA_PASSWORD``.  No credentials at all: the device is used without authentication.
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml


class CredentialsError(ValueError):
    """Credentials that cannot be used; the text names the file or variable, never a secret."""


@dataclass(frozen=True)
class Credentials:
    user: str
    password: str = field(repr=False)
    source: str = ""  # where they came from (a file path or variable names), for the log

    def __str__(self) -> str:
        return f"user '{self.user}' from {self.source}"


def env_prefix(camera_id: str) -> str:
    return "PTZ_" + re.sub(r"[^A-Za-z0-9]", "_", camera_id).upper()


def check_private(path: Path) -> None:
    """CredentialsError unless ``path`` is a regular file no group or other may read or write."""
    try:
        st = path.stat()
    except OSError as exc:
        raise CredentialsError(f"credentials file {path}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise CredentialsError(f"credentials file {path}: not a regular file")
    if st.st_mode & 0o077:
        raise CredentialsError(f"credentials file {path} is accessible by group/others (mode "
                               f"{stat.S_IMODE(st.st_mode):o}): refused; chmod 600 {path}")


def load_credentials(camera_id: str, credentials_file: str = "",
                     env: Mapping[str, str] | None = None) -> Credentials | None:
    """The credentials of ``camera_id`` (module doc); None when none are configured."""
    environ = os.environ if env is None else env
    if credentials_file:
        path = Path(credentials_file).expanduser()
        check_private(path)
        try:
            raw = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as exc:
            why = type(exc).__name__
            raise CredentialsError(f"credentials file {path}: cannot read it ({why})") from None
        entry = raw.get(camera_id, raw.get("default")) if isinstance(raw, dict) else None
        if entry is None:
            raise CredentialsError(f"credentials file {path}: no entry '{camera_id}' (nor 'default')")
        if not isinstance(entry, dict) or not isinstance(entry.get("user"), str) \
                or not isinstance(entry.get("password"), str):
            raise CredentialsError(f"credentials file {path}: entry '{camera_id}' needs user and password "
                                   "strings")
        return Credentials(entry["user"], entry["password"], str(path))
    for prefix in (env_prefix(camera_id), "PTZ_CAMERA"):
        user, password = environ.get(f"{prefix}_USER"), environ.get(f"{prefix}_PASSWORD")
        if user is not None or password is not None:
            if user is None or password is None:
                raise CredentialsError(f"{prefix}_USER and {prefix}_PASSWORD must be set together")
            return Credentials(user, password, f"${prefix}_USER/_PASSWORD")
    return None
