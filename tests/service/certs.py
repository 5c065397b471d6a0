"""Test-time certificates made with the openssl CLI (test_tls.py): CAs,
server and client certificates (EC P-256, one day), each with a random
serial. Nothing secret is checked in: everything lives in a temp dir.
"""
import os
import secrets
import subprocess


def openssl(*args, cwd):
    r = subprocess.run(["openssl", *args], cwd=cwd, capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        raise AssertionError(f"openssl {' '.join(args)} failed:\n{r.stderr}")
    return r.stdout


class Issued:
    """A certificate and its key on disk."""

    def __init__(self, cert, key, serial):
        self.cert = cert
        self.key = key
        self.serial = serial

    def pem(self):
        """(key, certificate) bytes, as grpc.ssl_channel_credentials takes them."""
        with open(self.key, "rb") as k, open(self.cert, "rb") as c:
            return k.read(), c.read()


class CertAuthority:
    def __init__(self, directory, name):
        self.dir = directory
        self.name = name
        self.key = os.path.join(directory, f"{name}.key")
        self.cert = os.path.join(directory, f"{name}.pem")
        openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                "-nodes", "-keyout", self.key, "-out", self.cert, "-days", "1",
                "-subj", f"/O=rotsync tests/CN={name}",
                "-addext", "basicConstraints=critical,CA:TRUE",
                "-addext", "keyUsage=critical,keyCertSign,cRLSign",
                "-set_serial", str(secrets.randbits(63)), cwd=directory)
        os.chmod(self.key, 0o600)

    def pem(self):
        with open(self.cert, "rb") as f:
            return f.read()

    def issue(self, name, cn, dns=(), ips=(), usage="serverAuth"):
        """A certificate for `cn` (and SAN entries `dns`, `ips`) signed by
        this CA, as name.pem and name.key in the CA's directory."""
        key = os.path.join(self.dir, f"{name}.key")
        csr = os.path.join(self.dir, f"{name}.csr")
        cert = os.path.join(self.dir, f"{name}.pem")
        ext = os.path.join(self.dir, f"{name}.ext")
        sans = [f"DNS:{d}" for d in dns] + [f"IP:{i}" for i in ips]
        with open(ext, "w") as f:
            f.write("basicConstraints=critical,CA:FALSE\n")
            f.write("keyUsage=critical,digitalSignature\n")
            f.write(f"extendedKeyUsage={usage}\n")
            if sans:
                f.write(f"subjectAltName={','.join(sans)}\n")
        openssl("req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                "-nodes", "-keyout", key, "-out", csr, "-subj", f"/O=rotsync tests/CN={cn}",
                cwd=self.dir)
        os.chmod(key, 0o600)
        serial = secrets.randbits(63)
        openssl("x509", "-req", "-in", csr, "-CA", self.cert, "-CAkey", self.key,
                "-set_serial", str(serial), "-days", "1", "-extfile", ext, "-out", cert,
                cwd=self.dir)
        return Issued(cert, key, serial)

    def server(self, name="server", cn="localhost"):
        return self.issue(name, cn, dns=("localhost",), ips=("127.0.0.1",), usage="serverAuth")

    def client(self, name, cn=None, dns=None):
        cn = cn or name
        return self.issue(name, cn, dns=(dns or cn,), usage="clientAuth")


def serial_of(pem_path):
    """The serial number of a PEM certificate (the openssl CLI reads it)."""
    out = openssl("x509", "-in", pem_path, "-noout", "-serial", cwd=os.path.dirname(pem_path))
    return int(out.strip().split("=", 1)[1], 16)
