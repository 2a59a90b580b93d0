"""Who may command the cell from the panel, ROS-free: with a token file, motion (Execute) needs the operator token
and viewers may only stop it (anyone who sees something wrong must be able to: ISO 13850's principle for a stop);
without one, everyone who reaches the page (localhost unless --host says otherwise) is an operator."""

from __future__ import annotations

import hmac
from dataclasses import dataclass
from pathlib import Path

TOKEN_HEADER = "X-Operator-Token"
MIN_TOKEN_LENGTH = 16  # characters of a token file's first line


@dataclass(frozen=True)
class Access:
    token: str | None  # None: no token required

    @classmethod
    def from_file(cls, path: Path | None) -> Access:
        """The token in path's first line (ValueError when shorter than MIN_TOKEN_LENGTH), or no token."""
        if path is None:
            return cls(None)
        lines = Path(path).read_text().splitlines()
        token = lines[0].strip() if lines else ""
        if len(token) < MIN_TOKEN_LENGTH:
            raise ValueError(
                f"--token-file {path}: the token has {len(token)} characters, at least {MIN_TOKEN_LENGTH} needed"
            )
        return cls(token)

    def may_command(self, presented: str | None) -> bool:
        """True when a command with the presented token (or none) may be carried out."""
        if self.token is None:
            return True
        return presented is not None and hmac.compare_digest(presented.encode(), self.token.encode())

    def role(self, presented: str | None) -> str:
        """'operator' when presented may command, else 'viewer'."""
        return "operator" if self.may_command(presented) else "viewer"
