"""Who may talk to the control server: the request guard.

The GUI server moves real servos, so it must not obey any web page that
happens to be open in the user's browser. Three checks, all needed:

* **Host** must be ``127.0.0.1:PORT`` or ``localhost:PORT``. A page on an
  attacker's domain that re-points its DNS name at 127.0.0.1 (DNS
  rebinding) sends its own name as Host, and is refused.
* **Origin**, when the browser sends one, must be the server's own
  (``http://127.0.0.1:PORT`` or ``http://localhost:PORT``). Cross-site
  ``fetch`` or form posts carry the foreign origin (or ``null``).
* **Token**: every request carries the random token printed in the URL at
  start, as a ``token`` query parameter or an ``X-Topo-Token`` header
  (as notebook servers do). Another page cannot read it, so it cannot
  forge a request even where a browser omits Origin.

:func:`refusal` is a pure function of the request's headers and query, so
it is tested without a socket.

Examples
--------
>>> guard = Guard(port=8765, token="s3cret")
>>> guard.refusal({"Host": "127.0.0.1:8765", "X-Topo-Token": "s3cret"}, {})
>>> guard.refusal({"Host": "127.0.0.1:8765"}, {"token": ["s3cret"]})
>>> guard.refusal({"Host": "evil.example:8765", "X-Topo-Token": "s3cret"}, {})
"host 'evil.example:8765' is not this server"
>>> guard.refusal({"Host": "localhost:8765", "Origin": "https://evil.example",
...                "X-Topo-Token": "s3cret"}, {})
"origin 'https://evil.example' is not this server"
>>> guard.refusal({"Host": "localhost:8765"}, {"token": ["guess"]})
'missing or wrong token'
"""

from __future__ import annotations

import hmac
import secrets
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Guard", "new_token", "TOKEN_HEADER"]

#: Header the page uses to send the token with its API requests.
TOKEN_HEADER = "X-Topo-Token"

#: Names the loopback server may be addressed by.
_LOCAL_NAMES = ("127.0.0.1", "localhost")


def new_token() -> str:
    """Return a fresh random URL-safe token (192 bits).

    >>> len(new_token()) >= 32 and new_token() != new_token()
    True
    """
    return secrets.token_urlsafe(24)


def _header(headers: Mapping[str, str], name: str) -> str | None:
    """Case-insensitive header lookup (plain dicts in tests, Message objects live)."""
    value = headers.get(name)
    if value is None:
        lowered = name.lower()
        for key, item in headers.items():
            if key.lower() == lowered:
                return item
    return value


@dataclass(frozen=True, slots=True)
class Guard:
    """Checks Host, Origin and token of a request to the server on ``port``."""

    port: int
    token: str

    @property
    def hosts(self) -> tuple[str, ...]:
        """Accepted ``Host`` header values."""
        return tuple(f"{name}:{self.port}" for name in _LOCAL_NAMES)

    @property
    def origins(self) -> tuple[str, ...]:
        """Accepted ``Origin`` header values (the server's own origin)."""
        return tuple(f"http://{host}" for host in self.hosts)

    def refusal(self, headers: Mapping[str, str], query: Mapping[str, Sequence[str]], *,
                token: bool = True) -> str | None:
        """Return why a request must be refused (403), or None to serve it.

        Parameters
        ----------
        headers : mapping
            Request headers (case-insensitive lookup).
        query : mapping of str to list of str
            Parsed query string, as :func:`urllib.parse.parse_qs` returns it.
        token : bool
            Whether the token is needed (False only for the page's public
            script and style sheet, which a browser fetches without it;
            Host and Origin are still checked).

        >>> Guard(8765, "s3cret").refusal({"Host": "127.0.0.1:8765"}, {}, token=False)
        """
        host = _header(headers, "Host")
        if host not in self.hosts:
            return f"host {host!r} is not this server"
        origin = _header(headers, "Origin")
        if origin is not None and origin not in self.origins:
            return f"origin {origin!r} is not this server"
        if not token:
            return None
        offered = _header(headers, TOKEN_HEADER)
        if offered is None:
            values = query.get("token") or [""]
            offered = values[0]
        # Constant-time comparison: the token must not leak through timing.
        if not hmac.compare_digest(offered.encode(), self.token.encode()):
            return "missing or wrong token"
        return None
