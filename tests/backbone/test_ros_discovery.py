"""How a ROS 2 graph sees wolfnav's processes, checked from a plain zenoh session the way the bridge
and rmw_zenoh_cpp read it (wolfnav.bus.rosgraph has the formats): every endpoint of a controller
announced, in bridge mode and in rmw_zenoh mode; in rmw_zenoh mode odom, scan, plan and goal_pose
in rmw_zenoh's form (key, attachment; plan and goal as transient-local caches) drive the
controller, and its cmd_vel comes back on rmw_zenoh's key with a well-formed attachment."""
from __future__ import annotations

import threading
import time

import pytest
import zenoh
import zenoh.ext as zext

from wolfnav import topics
from wolfnav.bus import BusOptions, rosgraph as rg
from wolfnav.bus.discovery import type_hash
from wolfnav.errors import InputError
from wolfnav.schemas import codec, messages as m
from wolfnav.sim2d.world import Sim
from wolfnav.world.scenario import load_scenario
from tests.procs import spawn, stop
from tests.rosside import RosSide, bridge_routes, expected

SCENARIO = load_scenario("paper-s1")


def test_mode_comes_from_option_or_environment_and_is_checked():
    assert BusOptions.from_args(None, env={}).ros_discovery == "bridge"
    assert BusOptions.from_args(None, env={"WOLFNAV_ROS_DISCOVERY": "rmw_zenoh", "ROS_DOMAIN_ID": "7"}) \
        .ros_domain_id == 7
    with pytest.raises(InputError, match="--ros-discovery"):
        BusOptions.from_args(None, env={"WOLFNAV_ROS_DISCOVERY": "dds"})
    with pytest.raises(InputError, match="ROS_DOMAIN_ID"):
        BusOptions.from_args(None, env={"ROS_DOMAIN_ID": "x"})
    assert BusOptions(ros_discovery="rmw_zenoh").to_env()["WOLFNAV_ROS_DISCOVERY"] == "rmw_zenoh"


def rmw_key(key: str, hash_: str | None = None) -> str:
    t = topics.type_of(key)
    return rg.rmw_data_key(0, "/" + key, t, hash_ or type_hash(t))


@pytest.mark.process
def test_ros_graph_sees_both_modes_and_rmw_zenoh_messages_drive_the_controller(router):
    ros = RosSide(router)
    cmds: list[tuple[float, tuple[float, float], bytes | None]] = []
    got = threading.Condition()

    def on_cmd(sample: zenoh.Sample) -> None:
        msg = codec.decode(topics.type_of("cmd_vel"), sample.payload.to_bytes())
        with got:
            cmds.append((m.to_sec(msg.header.stamp), (msg.twist.linear.x, msg.twist.angular.z),
                         sample.attachment.to_bytes() if sample.attachment is not None else None))
            got.notify_all()
    cmd_sub = ros.session.declare_subscriber(rmw_key("cmd_vel"), on_cmd)
    native = spawn(["controller", "--scenario", "paper-s1"], router, env={"WOLFNAV_ROS_DISCOVERY": "rmw_zenoh"})
    bridged = spawn(["controller", "--scenario", "paper-s1", "--ros-discovery", "bridge"], router)
    try:
        want = expected("controller")
        ros.wait(lambda _: ros.bridge_routes() == want and
                 {(e.kind, e.topic, e.type, e.qos) for e in ros.rmw_entities() if e.kind != "NN"} == want)
        entities = ros.rmw_entities()
        nodes = [e for e in entities if e.kind == "NN"]
        assert [(n.node, n.namespace, n.enclave) for n in nodes] == [("wolfnav_controller", "/", "/")]
        assert {e.zid for e in entities} == {nodes[0].zid}  # every endpoint belongs to that node's session
        assert all(e.type_hash == type_hash(e.type) for e in entities if e.kind != "NN")
        assert all(r.type_hash == type_hash(r.type) for r in bridge_routes(ros.tokens))

        # The ROS side publishes as rmw_zenoh does: plan and goal transient local (a cache the
        # controller's history query reads), odom and scan plain, every message with an attachment.
        gid = bytes(range(16))
        seq = iter(range(1, 10_000))

        def att() -> bytes:
            return rg.pack_attachment(rg.Attachment(next(seq), time.time_ns(), gid))
        cached = {k: zext.declare_advanced_publisher(ros.session, rmw_key(k), cache=zext.CacheConfig(max_samples=1),
                                                     publisher_detection=True) for k in ("plan", "goal_pose")}
        cached["plan"].put(codec.encode(topics.type_of("plan"), m.path(0.0, [SCENARIO.robot.start, (4.5, 4.5),
                                                                              SCENARIO.robot.goal])), attachment=att())
        cached["goal_pose"].put(codec.encode(topics.type_of("goal_pose"), m.pose_stamped(0.0, *SCENARIO.robot.goal)),
                                attachment=att())
        odom, scan = (ros.session.declare_publisher(rmw_key(k)) for k in ("odom", "scan"))
        deadline = time.monotonic() + 10
        while not (odom.matching_status.matching and scan.matching_status.matching) and time.monotonic() < deadline:
            time.sleep(0.01)
        sim = Sim(SCENARIO)
        for _ in range(20):
            t = sim.t
            odom.put(codec.encode("nav_msgs/msg/Odometry", m.odometry(t, *sim.pose, *sim.velocity)), attachment=att())
            lid = sim.lidar
            scan.put(codec.encode("sensor_msgs/msg/LaserScan", m.laser_scan(
                t, sim.scan(), lid.angle_min_rad, lid.angle_increment_rad, lid.range_min_m, lid.range_max_m,
                lid.scan_period_s)), attachment=att())
            with got:
                assert got.wait_for(lambda: any(abs(c[0] - t) < 1e-9 for c in cmds), 5.0), f"no cmd_vel for t={t}"
                v, w = next(c[1] for c in cmds if abs(c[0] - t) < 1e-9)
            sim.set_command(v, w)
            sim.advance(0.1)
        assert sim.velocity[0] > 0.1, "the controller never drove: plan or goal did not reach it"

        atts = [rg.unpack_attachment(c[2]) for c in cmds]  # raises on a malformed one
        assert [a.sequence_number for a in atts] == list(range(1, len(atts) + 1))
        assert len({a.gid for a in atts}) == 1
        pub = next(t for t in ros.tokens if t.startswith("@ros2_lv/") and "/MP/" in t and "%cmd_vel/" in t)
        assert atts[0].gid == rg.gid_of(pub)
        assert all(abs(a.source_timestamp_ns - time.time_ns()) < 60e9 for a in atts)
    finally:
        cmd_sub.undeclare()
        codes = stop(native), stop(bridged)
        ros.close()
    assert codes == (0, 0), native.stderr.read().decode()[-2000:] + bridged.stderr.read().decode()[-2000:]
