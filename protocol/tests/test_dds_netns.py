"""Responder and scripted client in two network namespaces joined by a veth pair (two "boards"),
with the two-host Cyclone config. Needs root and iproute2; the namespaces are always removed."""
import os
import shutil
import subprocess
import uuid

import pytest

from hil.client import testing as H
from hil.protocol import REPO_ROOT

pytestmark = [
    pytest.mark.netns,
    pytest.mark.skipif(os.geteuid() != 0, reason="needs root for ip netns"),
    pytest.mark.skipif(shutil.which("ip") is None, reason="needs iproute2 (ip)"),
    pytest.mark.skipif(not H.responder_path().exists(), reason=f"{H.responder_path()} not built"),
]


def ip(*args):
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture
def two_boards():
    tag = uuid.uuid4().hex[:6]
    ns_a, ns_b = f"ph-a-{tag}", f"ph-b-{tag}"
    veth_a, veth_b = f"pha{tag}", f"phb{tag}"
    addr_a, addr_b = "10.231.7.1", "10.231.7.2"
    try:
        ip("netns", "add", ns_a)
        ip("netns", "add", ns_b)
        ip("link", "add", veth_a, "type", "veth", "peer", "name", veth_b)
        ip("link", "set", veth_a, "netns", ns_a)
        ip("link", "set", veth_b, "netns", ns_b)
        for ns, dev, addr in ((ns_a, veth_a, addr_a), (ns_b, veth_b, addr_b)):
            ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
            ip("-n", ns, "link", "set", dev, "up")
            ip("-n", ns, "link", "set", "lo", "up")
        yield (ns_a, veth_a, addr_a), (ns_b, veth_b, addr_b)
    finally:
        for ns in (ns_a, ns_b):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)  # also removes the veth


@pytest.mark.parametrize("script", ["conformance.yaml", "errors.yaml"])
def test_script_across_namespaces(two_boards, script):
    (ns_a, veth_a, addr_a), (ns_b, veth_b, addr_b) = two_boards
    domain = H.random_domain()
    env_a = H.dds_env(H.TWO_HOSTS_CONFIG, PANOHEAD_DDS_IFACE=veth_a, PANOHEAD_DDS_PEER=addr_b)
    env_b = H.dds_env(H.TWO_HOSTS_CONFIG, PANOHEAD_DDS_IFACE=veth_b, PANOHEAD_DDS_PEER=addr_a)
    server = H.ServerProcess(["ip", "netns", "exec", ns_a, str(H.responder_path()), "--domain", str(domain),
                              "--homing-ms", "100"], env_a)
    try:
        r = H.run_client(["--domain", str(domain), "run", str(REPO_ROOT / "hil" / "scripts" / script)], env_b,
                         prefix=["ip", "netns", "exec", ns_b])
        assert r.returncode == 0, r.stdout + r.stderr
        assert "PASSED" in r.stdout
    finally:
        server.stop()
