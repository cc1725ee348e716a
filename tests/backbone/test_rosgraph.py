"""wolfnav.bus.rosgraph against values from outside our code: rmw_zenoh's docs/design.md examples,
the std_msgs/String RIHS01 hash, zenoh-ext's own serializer, and the bridge's QoS test cases."""
import pytest
import zenoh.ext as zext

from wolfnav.bus import rosgraph as rg
from wolfnav.schemas import codec

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
# rmw_zenoh docs/design.md: the talker of demo_nodes_cpp, ROS_DOMAIN_ID=2
TALKER_PUB = ("@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/"
              "std_msgs::msg::dds_::String_/" + STRING_HASH + "/::,7:,:,:,,")
LISTENER_NODE = "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"


def test_rihs01_of_std_msgs_string_is_the_published_one():
    assert codec.TYPESTORE.hash_rihs01("std_msgs/msg/String") == STRING_HASH


def test_rmw_data_key_is_design_md_example():
    assert rg.rmw_data_key(0, "/chatter", "std_msgs/msg/String", STRING_HASH) == \
        "0/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    assert rg.rmw_data_key(0, rg.ros_topic("chatter", "robot1"), "std_msgs/msg/String", STRING_HASH) == \
        "0/robot1/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    assert rg.parse_rmw_data_key("0/robot1/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH) == \
        (0, "/robot1/chatter", "std_msgs/msg/String", STRING_HASH)


def test_rmw_tokens_parse_and_format_back():
    pub = rg.parse_rmw_token(TALKER_PUB)
    assert (pub.domain, pub.kind, pub.namespace, pub.node, pub.topic, pub.type, pub.type_hash) == \
        (2, "MP", "/", "talker", "/chatter", "std_msgs/msg/String", STRING_HASH)
    assert pub.qos == rg.Qos(reliable=True, transient_local=False, depth=7)
    assert rg.rmw_token(pub) == TALKER_PUB
    node = rg.parse_rmw_token(LISTENER_NODE)
    assert (node.kind, node.node, node.nid, node.eid, node.topic) == ("NN", "listener", "0", "0", "")
    assert rg.rmw_token(node) == LISTENER_NODE


def test_rmw_qos_writes_only_what_differs_from_the_default():
    assert rg.rmw_qos(rg.Qos(depth=10)) == "::,10:,:,:,,"  # the listener of design.md
    assert rg.rmw_qos(rg.LATCHED) == ":1:,1:,:,:,,"
    assert rg.rmw_qos(rg.Qos(reliable=False, depth=42)) == "2::,:,:,:,,"
    assert rg.parse_rmw_qos(":1:,1:,:,:,,") == rg.LATCHED
    with pytest.raises(rg.FormatError):
        rg.parse_rmw_qos("9::,:,:,:,,")


def test_namespaced_endpoint_mangles_slashes():
    e = rg.RmwEntity(0, "ab12", "0", "3", "MS", "/", "/robot1", "wolfnav_sim", "/robot1/cmd_vel",
                     "geometry_msgs/msg/TwistStamped", "RIHS01_x", rg.VOLATILE)
    tok = rg.rmw_token(e)
    assert tok == ("@ros2_lv/0/ab12/0/3/MS/%/%robot1/wolfnav_sim/%robot1%cmd_vel/"
                   "geometry_msgs::msg::dds_::TwistStamped_/RIHS01_x/::,10:,:,:,,")
    assert rg.parse_rmw_token(tok) == e


def test_bridge_token_round_trip_and_escaping():
    tok = rg.bridge_token("1f2e", "MP", "robot1/plan", "nav_msgs/msg/Path", rg.LATCHED, "RIHS01_ab")
    assert tok == "@/1f2e/@ros2_lv/MP/robot1§plan/nav_msgs§msg§Path/:1:1:0,1:typehash=RIHS01_ab;"
    r = rg.parse_bridge_token(tok)
    assert (r.kind, r.key, r.type, r.qos, r.type_hash, r.keyless) == \
        ("MP", "robot1/plan", "nav_msgs/msg/Path", rg.LATCHED, "RIHS01_ab", True)


def test_bridge_qos_reads_the_bridges_own_cases():
    # zenoh-plugin-ros2dds liveliness_mgt.rs test_qos_key_expr: ":::", "K:::", "::1:", ":::0,3"
    assert rg.parse_bridge_qos(":::")[0] is True
    assert rg.parse_bridge_qos("K:::")[0] is False
    assert rg.parse_bridge_qos("::1:")[1].transient_local
    assert rg.parse_bridge_qos(":::0,3")[1].depth == 3
    with pytest.raises(rg.FormatError):
        rg.parse_bridge_token("@/z/@ros2_lv/XX/a/b/:::")


def test_attachment_is_zenoh_ext_serialisation():
    gid = bytes(range(16))
    ours = rg.pack_attachment(rg.Attachment(7, 1_700_000_000_123_456_789, gid))
    theirs = zext.z_serialize((zext.Int64(7), zext.Int64(1_700_000_000_123_456_789), gid)).to_bytes()
    assert ours == theirs and len(ours) == 33
    assert rg.unpack_attachment(ours) == rg.Attachment(7, 1_700_000_000_123_456_789, gid)
    with pytest.raises(rg.FormatError):
        rg.unpack_attachment(ours[:-1])


def test_type_names():
    assert rg.dds_type("geometry_msgs/msg/TwistStamped") == "geometry_msgs::msg::dds_::TwistStamped_"
    assert rg.ros_type("geometry_msgs::msg::dds_::TwistStamped_") == "geometry_msgs/msg/TwistStamped"
    assert rg.ros_topic("cmd_vel") == "/cmd_vel" and rg.ros_topic("sim/status", "r1") == "/r1/sim/status"
    assert rg.node_name("bench-pub") == "wolfnav_bench_pub"
    with pytest.raises(rg.FormatError):
        rg.ros_type("String")
