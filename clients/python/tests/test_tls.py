"""TLS as `gallop --tls-ca` and `--tls-client-cert/--tls-client-key` use it: a server
certificate checked against the given roots, and a client certificate for mutual TLS, made by
the openssl command line."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import grpc
import pytest

from gallop import Client, GallopError

from conftest import Gallopd


def _openssl(workdir: Path, *args: str) -> None:
    subprocess.run(["openssl", *args], cwd=workdir, check=True, capture_output=True)


def _ca(workdir: Path, name: str) -> None:
    _openssl(workdir, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-keyout", f"{name}.key", "-out", f"{name}.pem", "-days", "2",
             "-subj", f"/CN={name}")


def _issue(workdir: Path, ca: str, name: str) -> None:
    (workdir / f"{name}.ext").write_text(
        "basicConstraints=CA:FALSE\nsubjectAltName=DNS:localhost,IP:127.0.0.1\n"
    )
    _openssl(workdir, "req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}")
    _openssl(workdir, "x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey",
             f"{ca}.key", "-CAcreateserial", "-days", "2", "-out", f"{name}.pem",
             "-extfile", f"{name}.ext")


@pytest.fixture(scope="module")
def tls_server(gallopd_path, tmp_path_factory):
    if shutil.which("openssl") is None:
        pytest.skip("no openssl command line to make test certificates")
    workdir = tmp_path_factory.mktemp("tls")
    _ca(workdir, "server-ca")
    _issue(workdir, "server-ca", "server")
    _ca(workdir, "client-ca")
    _issue(workdir, "client-ca", "alice")
    _ca(workdir, "stranger-ca")
    process = Gallopd(gallopd_path, workdir, [
        "--tls-cert", str(workdir / "server.pem"), "--tls-key", str(workdir / "server.key"),
        "--tls-client-ca", str(workdir / "client-ca.pem"), "--tls-client-role", "reader",
    ])
    try:
        yield process, workdir
    finally:
        process.stop()


def test_mutual_tls_with_root_certificates_and_a_client_certificate(tls_server):
    process, certs = tls_server
    with Client(process.address, root_certificates=certs / "server-ca.pem",
                client_certificate=certs / "alice.pem", client_key=certs / "alice.key",
                timeout=30) as client:
        assert client.list().total_count == 0


def test_roots_that_did_not_sign_the_server_certificate_fail_unavailable(tls_server):
    process, certs = tls_server
    with Client(process.address, root_certificates=(certs / "stranger-ca.pem").read_bytes(),
                client_certificate=certs / "alice.pem", client_key=certs / "alice.key",
                timeout=30) as client:
        with pytest.raises(GallopError) as error:
            client.list()
    assert error.value.code == grpc.StatusCode.UNAVAILABLE


def test_a_client_certificate_without_its_key_is_refused_before_connecting(tls_server):
    process, certs = tls_server
    with pytest.raises(GallopError) as error:
        Client(process.address, root_certificates=certs / "server-ca.pem",
               client_certificate=certs / "alice.pem")
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
