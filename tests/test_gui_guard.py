"""The GUI request guard, without sockets: Host, Origin and token rules."""

from __future__ import annotations

from email.message import Message
from urllib.parse import parse_qs

import pytest

from topo.gui.guard import TOKEN_HEADER, Guard, new_token

TOKEN = new_token()
GUARD = Guard(port=48123, token=TOKEN)


def headers(**items: str) -> Message:
    """Real request headers as http.server parses them (case-insensitive)."""
    message = Message()
    for key, value in items.items():
        message[key.replace("_", "-")] = value
    return message


@pytest.mark.parametrize("host", ["127.0.0.1:48123", "localhost:48123"])
@pytest.mark.parametrize("origin", [None, "http://127.0.0.1:48123", "http://localhost:48123"])
def test_own_host_and_origin_with_the_token_pass(host, origin):
    sent = headers(Host=host, **({"Origin": origin} if origin else {}))
    assert GUARD.refusal(sent, parse_qs(f"token={TOKEN}")) is None
    sent[TOKEN_HEADER.lower()] = TOKEN          # header names are case-insensitive
    assert GUARD.refusal(sent, {}) is None


@pytest.mark.parametrize("host", [None, "", "127.0.0.1", "localhost", "127.0.0.1:48124", "[::1]:48123",
                                  "evil.example:48123", "127.0.0.1.evil.example:48123", "0.0.0.0:48123"])
def test_other_hosts_are_refused_even_with_the_token(host):
    sent = headers(**({"Host": host} if host is not None else {}))
    reason = GUARD.refusal(sent, parse_qs(f"token={TOKEN}"))
    assert reason is not None and reason.startswith("host")


@pytest.mark.parametrize("origin", ["null", "", "https://127.0.0.1:48123", "http://127.0.0.1:48124",
                                    "http://localhost", "http://evil.example", "http://127.0.0.1:48123.evil"])
def test_other_origins_are_refused_even_with_the_token(origin):
    reason = GUARD.refusal(headers(Host="127.0.0.1:48123", Origin=origin, X_Topo_Token=TOKEN), {})
    assert reason == f"origin {origin!r} is not this server"


# the queries are made from the random token inside the test, so the test ids are the same in every process
@pytest.mark.parametrize("query", ["", "token=", "token={short}", "token={token}x", "token={upper}", "tok={token}"])
def test_missing_or_wrong_tokens_are_refused(query):
    query = query.format(token=TOKEN, short=TOKEN[:-1], upper=TOKEN.upper())
    assert GUARD.refusal(headers(Host="127.0.0.1:48123"), parse_qs(query)) == "missing or wrong token"


def test_a_wrong_header_token_is_not_rescued_by_a_right_query_token():
    sent = headers(Host="127.0.0.1:48123", X_Topo_Token="wrong")
    assert GUARD.refusal(sent, parse_qs(f"token={TOKEN}")) == "missing or wrong token"


def test_non_ascii_tokens_are_refused_not_crashed():
    assert GUARD.refusal(headers(Host="127.0.0.1:48123"), {"token": ["tökén"]}) == "missing or wrong token"


def test_tokens_are_long_random_and_url_safe():
    tokens = {new_token() for _ in range(200)}
    assert len(tokens) == 200
    assert all(len(t) >= 32 and t.replace("-", "").replace("_", "").isalnum() for t in tokens)
