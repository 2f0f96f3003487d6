"""TLS for a Dask cluster (docs/dask-security.md): the one credential every party
presents, and the refusal of a scheduler address that would run unprotected.

A Dask scheduler runs the pickles it is sent, so whoever reaches it can run code on
the cluster: plain TCP is accepted only on the loopback interface unless the user
says the network is trusted.
"""

from __future__ import annotations

import os
from typing import Any

from ..des.errors import ModelError

__all__ = ["dask_security", "check_address"]

#: Hosts a plain-TCP scheduler address may name (this machine only).
_LOOPBACK = ("127.", "localhost", "[::1]", "::1")


def dask_security(
    ca_file: str | os.PathLike[str],
    cert_file: str | os.PathLike[str],
    key_file: str | os.PathLike[str],
) -> Any:
    """A :class:`distributed.security.Security` for a TLS cluster with one shared
    credential: every party (scheduler, workers, this client) presents ``cert_file``
    (its private key ``key_file``) signed by the CA of ``ca_file``, and encryption is
    required. See docs/dask-security.md for making the files and starting the cluster.
    """
    try:
        from distributed.security import Security
    except ImportError as exc:
        from ..foundation.extras import missing_extra

        raise missing_extra("dask.distributed", "dist") from exc
    files = {"CA file": ca_file, "certificate": cert_file, "key": key_file}
    for what, path in files.items():
        if not os.path.isfile(path):
            raise ModelError(f"Dask TLS: the {what} {os.fspath(path)!r} is not a file")
    cert, key = os.fspath(cert_file), os.fspath(key_file)
    return Security(
        tls_ca_file=os.fspath(ca_file),
        tls_client_cert=cert,
        tls_client_key=key,
        tls_scheduler_cert=cert,
        tls_scheduler_key=key,
        tls_worker_cert=cert,
        tls_worker_key=key,
        require_encryption=True,
    )


def check_address(scheduler: str, security: Any, allow_insecure: bool) -> None:
    """Refuse plain TCP to another machine (Dask moves pickles: who reaches the
    scheduler runs code) unless ``allow_insecure``; a ``tls://`` address needs TLS
    settings, given or in Dask's own configuration (``distributed.comm.tls``)."""
    proto, sep, rest = scheduler.partition("://")
    if not sep:
        proto, rest = "tcp", scheduler
    host = rest.rsplit(":", 1)[0] if rest.count(":") == 1 or rest.startswith("[") else rest
    if proto == "tcp" and not host.startswith(_LOOPBACK) and not allow_insecure:
        raise ModelError(
            f"scheduler {scheduler}: plain TCP to another machine is refused (whoever "
            "reaches a Dask scheduler can run code on it); use TLS, a tls:// scheduler with "
            "--tls-ca-file/--tls-cert/--tls-key (docs/dask-security.md), or --insecure "
            "on a network you trust"
        )
    if proto == "tls" and security is not None and not getattr(security, "tls_ca_file", None):
        raise ModelError(
            f"scheduler {scheduler}: TLS needs a CA file, certificate and key "
            "(--tls-ca-file/--tls-cert/--tls-key or distributed.comm.tls in Dask's config)"
        )
