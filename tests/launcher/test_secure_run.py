"""`wolfnav run` on a closed bus: --zenoh-config (or WOLFNAV_ZENOH_CONFIG) reaches the launcher's
router and every service it starts. Over mutual TLS the run reaches its goal and a session without
a certificate of our CA is refused; with the shipped access-control example an outside session
holding such a certificate can talk on the bus, but its cmd_vel never reaches anyone."""
import json
import threading
import time
from pathlib import Path

import pytest

from wolfnav.bus import BusOptions, Node
from wolfnav.logs.reader import read_log
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from tests.pki import make_ca, make_leaf, write_ca, write_pair
from tests.procs import REPO, free_port, spawn, stop, wait_port

pytestmark = pytest.mark.process

EXAMPLE = REPO / "examples" / "zenoh" / "run-mtls-acl.json5"
MARK_V = 0.0123  # the outsider's cmd_vel speed, to find it in the recording


@pytest.fixture
def certs(tmp_path):
    ca_key, ca_cert = make_ca("wolfnav test CA")
    d = tmp_path / "certs"
    d.mkdir()
    files = {"ca": write_ca(d, "ca", ca_cert)}
    for name, cn in (("run", "wolfnav-run"), ("operator", "operator")):
        files[name] = write_pair(d, name, *make_leaf(cn, ca_key, ca_cert))
    rogue_key, rogue_ca = make_ca("rogue CA")
    files["mallory"] = write_pair(d, "mallory", *make_leaf("operator", rogue_key, rogue_ca))
    return tmp_path, files


def client_config(path: Path, files, who, port) -> str:
    tls = {"root_ca_certificate": files["ca"]}
    if who:
        key, cert = files[who]
        tls.update(connect_private_key=key, connect_certificate=cert, enable_mtls=True)
    path.write_text(json.dumps({
        "mode": "client", "connect": {"endpoints": [f"tls/127.0.0.1:{port}"]},
        "scouting": {"multicast": {"enabled": False}}, "timestamping": {"enabled": True},
        "transport": {"link": {"tls": tls}},
    }))
    return str(path)


def start_run(tmp, port, *extra, env=None):
    """The run, its output in files (a pipe nobody reads while the test talks on the bus could fill)."""
    log = tmp / "run.mcap"
    with open(tmp / "run.out", "wb") as out, open(tmp / "run.err", "wb") as err:
        proc = spawn(["run", "paper-s1", "--rate", "0", "--json", "--quiet", "--record", str(log),
                      "--service-logs", str(tmp / "run.services"), *extra], env=env, stdout=out, stderr=err)
    wait_port(port, timeout_s=60)
    return proc, log


def finish(proc, tmp, timeout=240):
    try:
        proc.wait(timeout)
    finally:
        stop(proc)
    return proc.returncode, (tmp / "run.out").read_text(), (tmp / "run.err").read_text(errors="replace")


def test_a_mutual_tls_run_from_the_environment_variable(certs):
    tmp, files = certs
    port = free_port()
    key, cert = files["run"]
    conf = tmp / "tls.json5"
    conf.write_text(json.dumps({
        "mode": "router",
        "listen": {"endpoints": {"router": [f"tls/127.0.0.1:{port}"], "peer": [], "client": []}},
        "scouting": {"multicast": {"enabled": False}}, "timestamping": {"enabled": True},
        "transport": {"link": {"tls": {"root_ca_certificate": files["ca"], "listen_private_key": key,
                                       "listen_certificate": cert, "connect_private_key": key,
                                       "connect_certificate": cert, "enable_mtls": True}}},
    }))
    proc, log = start_run(tmp, port, env={"WOLFNAV_ZENOH_CONFIG": str(conf)})
    # A certificate from another CA, or none, is refused at the handshake.
    for who in ("mallory", None):
        with pytest.raises(Exception, match="(?i)unable to connect|tls|handshake|certificate"):
            Node("outsider", BusOptions(zenoh_config=client_config(tmp / f"bad-{who}.json5", files, who, port)),
                 strict=False)
    code, out, err = finish(proc, tmp)
    s = json.loads(out)
    assert code == 0 and s["reached"], err[-3000:]
    # every service took the config: clients of the TLS router, no plain listening port of their own
    for name in ("recorder", "mapserver", "planner", "controller", "sim"):
        text = (tmp / "run.services" / f"{name}.log").read_text(errors="replace")
        assert "Traceback" not in text, (name, text[-2000:])
    assert len(read_log(log, keys=["odom"]).messages) > 100


def test_access_control_example_refuses_an_outsiders_cmd_vel(certs):
    tmp, files = certs
    port = free_port()
    # the shipped example, its certificates and port moved to this test's
    text = EXAMPLE.read_text().replace('"certs/', f'"{tmp}/certs/').replace("tls/127.0.0.1:7448", f"tls/127.0.0.1:{port}")
    conf = tmp / "acl.json5"
    conf.write_text(text)
    proc, log = start_run(tmp, port, "--zenoh-config", str(conf))
    operator = Node("operator", BusOptions(zenoh_config=client_config(tmp / "operator.json5", files, "operator", port)),
                    strict=False)
    seen_odom = threading.Event()
    operator.subscribe_raw("odom", lambda k, p, t: seen_odom.set(), history=False)
    drive = operator.raw_publisher("cmd_vel")
    say = operator.raw_publisher("rosout")
    sent = 0
    deadline = time.monotonic() + 240
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            drive.put(codec.encode("geometry_msgs/msg/TwistStamped", m.twist_stamped(1.0, MARK_V, 0.0)))
            say.put(codec.encode("rcl_interfaces/msg/Log", m.log(1.0, "operator", "operator was here", 20)))
            sent += 1
            time.sleep(0.05)
        code, out, err = finish(proc, tmp)
    finally:
        operator.close()
    s = json.loads(out)
    assert code == 0 and s["reached"], err[-3000:]
    assert sent > 10 and seen_odom.is_set(), "the operator was not connected during the run"
    rec = read_log(log, keys=["cmd_vel", "rosout"])
    speeds = [codec.decode("geometry_msgs/msg/TwistStamped", x.data).twist.linear.x
              for x in rec.messages if x.key == "cmd_vel"]
    said = [codec.decode("rcl_interfaces/msg/Log", x.data).msg for x in rec.messages if x.key == "rosout"]
    assert "operator was here" in said, "the operator's allowed messages did not arrive either"
    assert speeds and MARK_V not in speeds
