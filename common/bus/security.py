"""A secured run's Zenoh configs: its own CA, a TLS certificate for the router and one per role
(mutual TLS), a user and password per role, and the router's access control, so that the router,
not good manners, decides which role may put which message.

    files = generate(Path("runs/x/secure"), source="arm3", target="arm4")
    files.router_config            # python -m services.router --config ...
    files.client_config("target")  # python -m services.target_agent --zenoh-config ...

The templates are the files in ``common/bus/configs/`` (``router.json5``, ``client.json5``,
``access_control.json5``); every ``${name}`` in them is filled in here and nowhere else. Keys and
certificates are made with the ``openssl`` command line. Private keys, passwords and the
credentials file are written readable by their owner only (0600).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from string import Template

from common.bus.keys import validate_name

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ROUTER_TEMPLATE = CONFIG_DIR / "router.json5"
CLIENT_TEMPLATE = CONFIG_DIR / "client.json5"
ACL_TEMPLATE = CONFIG_DIR / "access_control.json5"
USERS = {"source-agent": "source", "embedding-learner": "learner", "target-agent": "target",
         "tool": "tool"}
"""The Zenoh user (and certificate common name) of each role."""
DAYS = 30
DEFAULT_HOSTS = ("localhost", "127.0.0.1")


@dataclass(frozen=True)
class SecureFiles:
    """Where one secured run's files are (all absolute)."""

    folder: Path

    @property
    def router_config(self) -> Path:
        return self.folder / "router.json5"

    @property
    def ca(self) -> Path:
        return self.folder / "ca.pem"

    def client_config(self, user: str) -> Path:
        """The client config of ``user`` (one of USERS' values) or of a role (USERS' keys)."""
        user = USERS.get(user, user)
        if user not in USERS.values():
            raise ValueError(f"no user {user!r}: one of {sorted(USERS.values())}")
        return self.folder / f"{user}.json5"


def _openssl(*args: str) -> None:
    exe = shutil.which("openssl")
    if exe is None:
        raise RuntimeError("the secured mode needs the openssl command line, which is not on "
                           "PATH")
    done = subprocess.run([exe, *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"openssl {' '.join(args[:2])} failed: {done.stderr.strip()}")


def _private(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` readable by its owner only, atomically."""
    tmp = path.with_name(path.name + ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    tmp.replace(path)


def _ec_key_and_csr(folder: Path, name: str, cn: str) -> tuple[Path, Path]:
    key, csr = folder / f"{name}-key.pem", folder / f"{name}.csr"
    _openssl("req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-keyout", str(key), "-out", str(csr), "-subj", f"/CN={cn}")
    key.chmod(0o600)
    return key, csr


def make_ca(folder: Path) -> None:
    """A fresh CA (ca.pem, ca-key.pem) in ``folder``."""
    key = folder / "ca-key.pem"
    _openssl("req", "-x509", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-keyout", str(key), "-out", str(folder / "ca.pem"), "-days", str(DAYS),
             "-subj", "/CN=ifs run CA", "-addext", "basicConstraints=critical,CA:TRUE",
             "-addext", "keyUsage=critical,keyCertSign,cRLSign")
    key.chmod(0o600)


def make_certificate(folder: Path, name: str, cn: str, *, server_hosts: tuple[str, ...] = ()
                     ) -> tuple[Path, Path]:
    """``<name>-key.pem`` and ``<name>-cert.pem`` signed by the CA in ``folder``: a server
    certificate for ``server_hosts`` (DNS names or IPs) if given, else a client one."""
    key, csr = _ec_key_and_csr(folder, name, cn)
    sans = ",".join(f"IP:{h}" if h.replace(".", "").isdigit() or ":" in h else f"DNS:{h}"
                    for h in server_hosts)
    ext = ["basicConstraints=CA:FALSE", "keyUsage=critical,digitalSignature",
           f"extendedKeyUsage={'serverAuth' if server_hosts else 'clientAuth'}",
           f"subjectAltName={sans}" if sans else f"subjectAltName=DNS:{cn}"]
    cert = folder / f"{name}-cert.pem"
    with tempfile.NamedTemporaryFile("w", suffix=".ext", dir=folder, delete=False) as fh:
        fh.write("\n".join(ext) + "\n")
    try:
        _openssl("x509", "-req", "-in", str(csr), "-CA", str(folder / "ca.pem"), "-CAkey",
                 str(folder / "ca-key.pem"), "-set_serial", str(secrets.randbits(63)),
                 "-days", str(DAYS), "-sha256", "-extfile", fh.name, "-out", str(cert))
    finally:
        Path(fh.name).unlink(missing_ok=True)
        csr.unlink(missing_ok=True)
    return key, cert


def _fill(template: Path, **values: object) -> str:
    """``template``'s text with each ``${name}`` replaced by ``values[name]`` as JSON (a string
    value is inserted as is when it is already JSON text: see ``raw``)."""
    return Template(template.read_text()).substitute(
        {k: v.text if isinstance(v, _Raw) else json.dumps(v) for k, v in values.items()})


@dataclass(frozen=True)
class _Raw:
    text: str


def access_control(source: str = "*", target: str = "*") -> str:
    """The router's access_control section (JSON5 text) for a run whose source speaks for robot
    ``source`` and whose target for ``target`` (``*``: any robot)."""
    for robot, what in ((source, "source robot"), (target, "target robot")):
        if robot != "*":
            validate_name(robot, what)
    return Template(ACL_TEMPLATE.read_text()).substitute(source=source, target=target)


def generate(folder: Path, *, source: str = "*", target: str = "*",
             listen: tuple[str, ...] = ("tls/127.0.0.1:7447",),
             hosts: tuple[str, ...] = DEFAULT_HOSTS) -> SecureFiles:
    """Make ``folder``'s CA, certificates, passwords, credentials and configs: the router's,
    listening on ``listen`` with a certificate valid for ``hosts``, and each role's, connecting
    to ``listen``'s first endpoint. Existing files in ``folder`` are replaced."""
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    folder.chmod(0o700)
    if not listen or not all(e.startswith("tls/") for e in listen):
        raise ValueError(f"a secured router listens on tls/ endpoints only, not {listen}")
    acl = access_control(source, target)
    make_ca(folder)
    router_key, router_cert = make_certificate(folder, "router", "router", server_hosts=hosts)
    passwords = {user: secrets.token_urlsafe(24) for user in ("router", *USERS.values())}
    _private(folder / "credentials.txt",
             "".join(f"{u}:{p}\n" for u, p in passwords.items() if u != "router"))
    files = SecureFiles(folder)
    _private(files.router_config, _fill(
        ROUTER_TEMPLATE, listen=list(listen), ca=str(files.ca), key=str(router_key),
        cert=str(router_cert), password=passwords["router"],
        credentials=str(folder / "credentials.txt"), access_control=_Raw(acl)))
    for user in USERS.values():
        key, cert = make_certificate(folder, user, user)
        _private(files.client_config(user), _fill(
            CLIENT_TEMPLATE, connect=[listen[0]], ca=str(files.ca), key=str(key),
            cert=str(cert), user=user, password=passwords[user]))
    return files
