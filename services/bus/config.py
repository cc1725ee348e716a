"""Bus options: `--connect/--listen/--namespace/--zenoh-config` and WOLFNAV_* variables -> zenoh Config.

Precedence: command line, then environment, then the zenoh config file, then our defaults.
Defaults keep everything on this machine: peer mode, listen on an ephemeral loopback port,
connect to a router at tcp/127.0.0.1:7447 (where `wolfnav router` and zenohd listen), multicast
scouting off. Peers that reach the same router learn of each other by gossip and link directly.

Environment (each optional; lists are comma-separated):
    WOLFNAV_CONNECT       endpoints to connect to, e.g. tcp/10.0.0.2:7447
    WOLFNAV_LISTEN        endpoints to listen on
    WOLFNAV_NAMESPACE     key prefix, e.g. robot1
    WOLFNAV_ZENOH_CONFIG  a zenoh JSON5 config file (TLS, access control, ...)
    WOLFNAV_MODE          peer | client | router
    WOLFNAV_ROS_DISCOVERY bridge | rmw_zenoh | off (how ROS 2 sees the services; wolfnav.bus.discovery)
    ROS_DOMAIN_ID         the ROS 2 domain of rmw_zenoh's keys (default 0), as ROS 2 reads it
    WOLFNAV_CMD_VEL_TYPE  twist_stamped | twist: the type cmd_vel carries (see below)

`--cmd-vel-type` is a bus option because it says what the bus carries, as Nav2's
enable_stamped_cmd_vel does: geometry_msgs/TwistStamped (default, Jazzy's) or a plain
geometry_msgs/Twist (many bases, Humble). Every service that publishes or subscribes cmd_vel
reads it through its Node, so all of them agree when they are given the same value.
"""
from __future__ import annotations

import argparse
import json
import os
from dataclasses import dataclass, field

import zenoh

from wolfnav.bus.rosgraph import DEFAULT_MODE as DEFAULT_ROS_DISCOVERY, MODES as ROS_DISCOVERY_MODES
from wolfnav.errors import InputError
from wolfnav.topics import CMD_VEL_TYPES

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
DEFAULT_LISTEN = "tcp/127.0.0.1:0"


@dataclass
class BusOptions:
    connect: list[str] = field(default_factory=list)
    listen: list[str] = field(default_factory=list)
    namespace: str = ""
    zenoh_config: str = ""
    mode: str = ""
    ros_discovery: str = DEFAULT_ROS_DISCOVERY
    ros_domain_id: int = 0
    cmd_vel_type: str = "twist_stamped"  # a CMD_VEL_TYPES word

    @classmethod
    def from_args(cls, args: argparse.Namespace | None = None, env: dict | None = None) -> "BusOptions":
        env = os.environ if env is None else env

        def pick_list(name: str, var: str) -> list[str]:
            given = getattr(args, name, None) if args is not None else None
            if given:
                return list(given)
            return [e.strip() for e in env.get(var, "").split(",") if e.strip()]

        def pick(name: str, var: str) -> str:
            given = getattr(args, name, None) if args is not None else None
            return given if given else env.get(var, "")

        opts = cls(
            connect=pick_list("connect", "WOLFNAV_CONNECT"),
            listen=pick_list("listen", "WOLFNAV_LISTEN"),
            namespace=pick("namespace", "WOLFNAV_NAMESPACE").strip("/"),
            zenoh_config=pick("zenoh_config", "WOLFNAV_ZENOH_CONFIG"),
            mode=pick("mode", "WOLFNAV_MODE"),
            ros_discovery=pick("ros_discovery", "WOLFNAV_ROS_DISCOVERY") or DEFAULT_ROS_DISCOVERY,
            ros_domain_id=_domain_id(env.get("ROS_DOMAIN_ID", "")),
            cmd_vel_type=pick("cmd_vel_type", "WOLFNAV_CMD_VEL_TYPE") or "twist_stamped",
        )
        opts.validate()
        return opts

    def validate(self) -> None:
        if self.mode and self.mode not in ("peer", "client", "router"):
            raise InputError(f"mode must be peer, client or router, not {self.mode!r}", field="--mode")
        for e in self.connect + self.listen:
            if "/" not in e:
                raise InputError(f"endpoint {e!r} is not of the form proto/address (e.g. tcp/127.0.0.1:7447)",
                                 field="--connect/--listen")
        if self.namespace and any(c in self.namespace for c in "*$?#"):
            raise InputError(f"namespace {self.namespace!r} may not contain * $ ? #", field="--namespace")
        if self.ros_discovery not in ROS_DISCOVERY_MODES:
            raise InputError(f"must be one of {', '.join(ROS_DISCOVERY_MODES)}, not {self.ros_discovery!r}",
                             field="--ros-discovery")
        if self.cmd_vel_type not in CMD_VEL_TYPES:
            raise InputError(f"must be {' or '.join(CMD_VEL_TYPES)}, not {self.cmd_vel_type!r}",
                             field="--cmd-vel-type")
        if self.zenoh_config and not os.path.isfile(self.zenoh_config):
            raise InputError("no such file", source=self.zenoh_config, field="--zenoh-config")

    def to_env(self) -> dict[str, str]:
        """The same options as WOLFNAV_* variables, for child processes."""
        env = {}
        if self.connect:
            env["WOLFNAV_CONNECT"] = ",".join(self.connect)
        if self.listen:
            env["WOLFNAV_LISTEN"] = ",".join(self.listen)
        if self.namespace:
            env["WOLFNAV_NAMESPACE"] = self.namespace
        if self.zenoh_config:
            env["WOLFNAV_ZENOH_CONFIG"] = self.zenoh_config
        if self.mode:
            env["WOLFNAV_MODE"] = self.mode
        if self.ros_discovery != DEFAULT_ROS_DISCOVERY:
            env["WOLFNAV_ROS_DISCOVERY"] = self.ros_discovery
        if self.cmd_vel_type != "twist_stamped":
            env["WOLFNAV_CMD_VEL_TYPE"] = self.cmd_vel_type
        return env

    def zenoh_config_object(self, default_mode: str = "peer") -> zenoh.Config:
        if self.zenoh_config:
            try:
                conf = zenoh.Config.from_file(self.zenoh_config)
            except Exception as exc:
                raise InputError(f"not a valid zenoh config: {exc}", source=self.zenoh_config) from None
            # The file rules; only what was asked for explicitly goes on top.
            if self.mode:
                conf.insert_json5("mode", json.dumps(self.mode))
            if self.connect:
                conf.insert_json5("connect/endpoints", json.dumps(self.connect))
            if self.listen:
                conf.insert_json5("listen/endpoints", json.dumps(self.listen))
            return conf
        mode = self.mode or default_mode
        conf = zenoh.Config()
        conf.insert_json5("mode", json.dumps(mode))
        conf.insert_json5("scouting/multicast/enabled", "false")
        listen = self.listen or ([] if mode == "client" else [DEFAULT_LISTEN])
        connect = self.connect or ([] if mode == "router" else [DEFAULT_ROUTER])
        conf.insert_json5("listen/endpoints", json.dumps(listen))
        conf.insert_json5("connect/endpoints", json.dumps(connect))
        # Advanced publishers (late-joiner caches) need sample timestamps.
        conf.insert_json5("timestamping/enabled", "true")
        if mode == "router":
            # zenoh's router waits scouting/delay (500 ms) in open() for peers to scout; with
            # multicast off there is no one to scout, and `wolfnav run` paid it before any service
            # could start. Peers connect to it; nothing else changes.
            conf.insert_json5("scouting/delay", "0")
        return conf


def _domain_id(text: str) -> int:
    if not text.strip():
        return 0
    if not text.strip().isdigit():
        raise InputError(f"must be a non-negative integer, not {text!r}", field="ROS_DOMAIN_ID")
    return int(text)


def add_ros_discovery_argument(p) -> None:
    p.add_argument("--ros-discovery", choices=list(ROS_DISCOVERY_MODES), metavar="|".join(ROS_DISCOVERY_MODES),
                   help="how ROS 2 sees the services: bridge (tokens for zenoh-bridge-ros2dds), rmw_zenoh "
                        "(rmw_zenoh_cpp's keys, tokens and attachments, no bridge) or off; "
                        "default $WOLFNAV_ROS_DISCOVERY, else bridge")


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("bus (defaults from WOLFNAV_* variables, then loopback only)")
    g.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help=f"zenoh endpoint to connect to, repeatable (default {DEFAULT_ROUTER})")
    g.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"zenoh endpoint to listen on, repeatable (default {DEFAULT_LISTEN})")
    g.add_argument("--namespace", metavar="NS", help="key prefix, e.g. robot1 (keys become robot1/cmd_vel)")
    g.add_argument("--zenoh-config", metavar="FILE", help="a zenoh JSON5 config (TLS, access control, ...)")
    g.add_argument("--mode", choices=["peer", "client", "router"], help="zenoh session mode (default peer)")
    add_ros_discovery_argument(g)
    g.add_argument("--cmd-vel-type", choices=list(CMD_VEL_TYPES), metavar="TYPE",
                   help="what cmd_vel carries: twist_stamped (geometry_msgs/TwistStamped, default, as Nav2 "
                        "on Jazzy) or twist (a plain geometry_msgs/Twist, as many bases and Humble)")
