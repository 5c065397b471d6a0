"""Credentials: bearer tokens (call metadata), TLS material, and the rule
that a token is never sent in clear beyond this machine.

A token is a string (a compact JWS) or a callable returning one; the
callable is called for every call and every stream start, so it can hand
out a fresh token when the old one nears its exp. Nothing here logs,
prints or puts a token into an exception message.
"""
import ipaddress


class PlaintextTokenError(ValueError):
    """A token would go in clear (no TLS) to an address beyond loopback.

    Raised before anything connects. Use TLS (root_certificates=..., or
    tls=True for the system's roots), or pass allow_plaintext_token=True
    when the path is private anyway (a TLS-terminating proxy on the same
    host, a sidecar)."""


def check_token(value):
    """The token as a str, whitespace around it removed; ValueError or
    TypeError (never showing the token) when it cannot be one."""
    if isinstance(value, bytes):
        try:
            value = value.decode("ascii")
        except UnicodeDecodeError:
            raise ValueError("the token is not ASCII") from None
    if not isinstance(value, str):
        raise TypeError(f"a token must be a str, not {type(value).__name__}")
    value = value.strip()
    if not value:
        raise ValueError("the token is empty")
    if value[:7].lower() == "bearer ":
        raise ValueError("pass the token without the 'Bearer ' prefix (the client adds it)")
    if any(not 0x21 <= ord(ch) <= 0x7E for ch in value):
        raise ValueError("the token holds a character that is not visible ASCII "
                         "(a compact JWS is base64url and dots)")
    return value


def token_source(token):
    """None, or a function returning the checked token for the next call."""
    if token is None:
        return None
    if callable(token):
        return lambda: check_token(token())
    fixed = check_token(token)
    return lambda: fixed


def bearer_metadata(source):
    """The call metadata for one call: () without a token."""
    if source is None:
        return ()
    return (("authorization", "Bearer " + source()),)


def _loopback_host_port(text, names=True):
    """True when HOST[:PORT] (IPv6 in brackets) names a loopback host
    (`localhost` only when `names`)."""
    if text.startswith("["):
        end = text.find("]")
        if end < 0:
            return False
        host = text[1:end]
    elif text.count(":") == 1:
        host = text.rsplit(":", 1)[0]
    else:
        host = text  # no port, or a bare IPv6 address
    host = host.split("%", 1)[0].rstrip(".").lower()  # zone id, a trailing dot
    if host == "localhost":
        return names
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        return False  # a name: not resolved here, so not known to be loopback
    if isinstance(address, ipaddress.IPv6Address) and address.ipv4_mapped:
        address = address.ipv4_mapped
    return address.is_loopback


def is_loopback_target(target):
    """True when a gRPC target only reaches this machine: a loopback
    address (127.0.0.0/8, ::1, ::ffff:127.x), localhost, or a Unix socket; in the forms
    HOST:PORT, dns:[//AUTHORITY/]HOST:PORT, ipv4:/ipv6:ADDR:PORT[,...],
    unix:PATH. Names are not resolved: any other name is not loopback."""
    t = (target or "").strip()
    lower = t.lower()
    if lower.startswith(("unix:", "unix-abstract:")):
        return True
    for scheme in ("ipv4:", "ipv6:"):
        if lower.startswith(scheme):
            addresses = t[len(scheme):].split(",")
            return bool(addresses) and all(_loopback_host_port(a) for a in addresses)
    for scheme in ("dns:", "passthrough:"):
        if lower.startswith(scheme):
            rest, authority = t[len(scheme):], ""
            if rest.startswith("//"):  # dns://AUTHORITY/HOST:PORT
                slash = rest.find("/", 2)
                if slash < 0:
                    return False
                authority, rest = rest[2:slash], rest[slash + 1:]
            # A DNS server of the caller's choosing may say what it likes of
            # "localhost": with one, only a literal address counts.
            return _loopback_host_port(rest, names=not authority)
    if "://" in t:
        return False  # a scheme not known here
    return _loopback_host_port(t)


def refuse_plaintext_token(address):
    raise PlaintextTokenError(
        f"refusing to send a bearer token without TLS to {address!r}, which is not a loopback "
        "address: give root_certificates (or tls=True) for TLS, or allow_plaintext_token=True "
        "if the connection is private all the same (a TLS-terminating proxy on this host)")


def _read(path):
    if path is None:
        return None
    with open(path, "rb") as f:
        return f.read()


def tls_files(root_certificates=None, private_key=None, certificate_chain=None):
    """Reads PEM files into the keyword arguments of Client:

        Client("rotsync.example:443", **tls_files(root_certificates="ca.pem"), token=t)
        Client(addr, **tls_files("ca.pem", "backend.key", "backend.pem"))   # mTLS

    Each argument is a file path or None; the result holds bytes (and
    tls=True, so that root_certificates=None means the system's roots)."""
    return {"root_certificates": _read(root_certificates), "private_key": _read(private_key),
            "certificate_chain": _read(certificate_chain), "tls": True}
