"""Zenoh session settings shared by ``emdb serve`` and the Zenoh driver: endpoints, scouting and authentication.

Networking rule: defaults and tests use explicit loopback endpoints (``tcp/127.0.0.1:PORT``) with multicast
scouting off, so nothing leaves the machine unless a user passes another endpoint. A server listening on a
non-loopback endpoint must authenticate its peers (Zenoh user/password; see :func:`require_auth_off_loopback`).
``eclipse-zenoh`` is an optional dependency (``pip install 'emdb-twin[wire]'``); it is imported only here.
"""

from __future__ import annotations

import ipaddress
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, Literal

from skills.errors import SkillsConfigError

if TYPE_CHECKING:
    import zenoh

#: Default endpoint of ``emdb serve`` and the driver.
DEFAULT_ENDPOINT: Final[str] = "tcp/127.0.0.1:7447"
PROTOCOLS: Final[tuple[str, ...]] = ("tcp", "udp", "tls", "quic")
Mode = Literal["peer", "client"]


def endpoint_host(endpoint: str) -> str:
    """The host part of ``proto/host:port`` (IPv6 hosts in brackets come back without them).

    Raises:
        SkillsConfigError: not of the form ``proto/host:port`` with a known protocol and a port number.
    """
    proto, slash, address = endpoint.partition("/")
    host, colon, port = address.rpartition(":")
    if not slash or proto not in PROTOCOLS or not colon or not host or not port.isdigit() or \
            not 0 < int(port) < 65536:
        raise SkillsConfigError(f"endpoint={endpoint!r}: expected PROTO/HOST:PORT with PROTO one of "
                                f"{', '.join(PROTOCOLS)}, e.g. {DEFAULT_ENDPOINT}")
    return host[1:-1] if host.startswith("[") and host.endswith("]") else host


def is_loopback(endpoint: str) -> bool:
    """True when ``endpoint``'s host is a loopback address (127.0.0.0/8, ::1) or ``localhost``."""
    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class Credentials:
    """Zenoh user/password authentication.

    Attributes:
        user: the user name the connecting side presents ("" none).
        password: its password.
        dictionary_file: ``user:password`` lines the listening side accepts ("" none).
    """

    user: str = ""
    password: str = ""
    dictionary_file: str = ""

    def __post_init__(self) -> None:
        if bool(self.user) != bool(self.password):
            raise SkillsConfigError("credentials: user and password go together (got only one of them)")
        if self.dictionary_file and not Path(self.dictionary_file).is_file():
            raise SkillsConfigError(f"credentials.dictionary_file={self.dictionary_file!r}: no such file")

    @property
    def any(self) -> bool:
        """True when some authentication is configured."""
        return bool(self.user or self.dictionary_file)

    @staticmethod
    def from_file(path: str | Path) -> Credentials:
        """Reads ``user:password`` from the first line of ``path`` (for the connecting side).

        Raises:
            SkillsConfigError: no such file, or its first line is not ``user:password``.
        """
        try:
            line = Path(path).read_text(encoding="utf-8").splitlines()[0].strip()
        except (OSError, IndexError) as error:
            raise SkillsConfigError(f"credentials file {str(path)!r}: cannot read a 'user:password' line") from error
        user, sep, password = line.partition(":")
        if not sep or not user or not password:
            raise SkillsConfigError(f"credentials file {str(path)!r}: expected 'user:password' on the first line")
        return Credentials(user, password)


@dataclass(frozen=True)
class TlsFiles:
    """TLS files of a ``tls/`` endpoint (PEM).

    Attributes:
        certificate: the listening side's certificate ("" none).
        private_key: its private key ("" none; goes with ``certificate``).
        root_ca: the certificate authority the connecting side trusts ("" none).
    """

    certificate: str = ""
    private_key: str = ""
    root_ca: str = ""

    def __post_init__(self) -> None:
        if bool(self.certificate) != bool(self.private_key):
            raise SkillsConfigError("tls: certificate and private key go together (got only one of them)")
        for name in ("certificate", "private_key", "root_ca"):
            path = getattr(self, name)
            if path and not Path(path).is_file():
                raise SkillsConfigError(f"tls.{name}={path!r}: no such file")

    @property
    def any(self) -> bool:
        """True when some TLS file is given."""
        return bool(self.certificate or self.root_ca)


def require_auth_off_loopback(endpoint: str, credentials: Credentials) -> None:
    """The listening rule: a non-loopback endpoint only with a user/password dictionary (or a TLS endpoint).

    Raises:
        SkillsConfigError: ``endpoint`` is not loopback and neither a dictionary nor ``tls/`` is configured.
    """
    if is_loopback(endpoint) or credentials.dictionary_file or endpoint.startswith("tls/"):
        return
    raise SkillsConfigError(f"listen endpoint {endpoint!r} is not loopback: pass --auth-dictionary FILE "
                            "(user:password lines) or use a tls/ endpoint")


def zenoh_config(mode: Mode, listen: tuple[str, ...] = (), connect: tuple[str, ...] = (),
                 credentials: Credentials | None = None, connect_timeout_s: float | None = None,
                 timestamping: bool = False, tls: TlsFiles | None = None) -> zenoh.Config:
    """A Zenoh config: ``mode``, the given endpoints only, multicast and gossip scouting off, optional auth.

    Args:
        mode: ``peer`` (the server) or ``client`` (the driver).
        listen: endpoints to listen on.
        connect: endpoints to connect to.
        credentials: user/password authentication (None: none).
        connect_timeout_s: how long opening the session tries the ``connect`` endpoints (None: Zenoh's default).
        timestamping: stamp every sample (what a publication cache, i.e. a transient-local topic, needs).
        tls: certificate and key of a listening ``tls/`` endpoint, the CA a connecting side trusts.
    """
    import zenoh

    for endpoint in (*listen, *connect):
        endpoint_host(endpoint)
    config = zenoh.Config()
    settings: dict[str, Any] = {
        "mode": mode,
        "listen/endpoints": list(listen),
        "connect/endpoints": list(connect),
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": False,
    }
    if timestamping:
        settings["timestamping/enabled"] = True
    if tls is not None:
        if tls.certificate:
            settings["transport/link/tls/listen_certificate"] = tls.certificate
            settings["transport/link/tls/listen_private_key"] = tls.private_key
        if tls.root_ca:
            settings["transport/link/tls/root_ca_certificate"] = tls.root_ca
    if connect_timeout_s is not None:
        settings["connect/timeout_ms"] = max(1, round(connect_timeout_s * 1000))
        settings["connect/exit_on_failure"] = True
    if credentials is not None and credentials.any:
        if credentials.user:
            settings["transport/auth/usrpwd/user"] = credentials.user
            settings["transport/auth/usrpwd/password"] = credentials.password
        if credentials.dictionary_file:
            settings["transport/auth/usrpwd/dictionary_file"] = credentials.dictionary_file
    for key, value in settings.items():
        config.insert_json5(key, json.dumps(value))
    return config
