"""The sim service's logic between the bus and the core: decoded messages in, messages out.

    h = SimHandler(Sim(load_scenario("paper-s2")), lockstep=True)
    h.on_message("plan", plan_msg)       # cmd_vel, goal_pose and plan, as the node decodes them
    out = h.start()                      # [(key, msg), ...] to publish at the current instant
    while True:
        out = h.step()                   # one 0.01 s physics step and what is due after it
        if h.awaiting is not None:       # lockstep: a control tick waits for its cmd_vel
            ...feed events until h.awaiting is None, or call h.lockstep_timeout()

No zenoh and no wall clock here: the node (sim2d/node.py) owns the session and paces the steps;
tests drive this class directly. Every stamp is sim time.

What is published at sim time t = steps · 0.01 s, in this order:
    rosout         a collision that began in the step just run (warning)
    tf_static      once, with the first messages (latched): base_link -> laser, the lidar's mount
    clock, odom    every odom_period_s (50 Hz), and at every scan instant
    tf             with every odom: odom -> base_link, the odom's pose and stamp
    sim/obstacles  every obstacles_period_s (10 Hz)
    scan           every lidar period (10 Hz by default): the control tick
    sim/status     with every scan
so odom(t) always precedes scan(t) and a controller can pair them by stamp.

Lockstep (`lockstep=True`): time stays at 0 until the first `plan`; meanwhile `idle()` gives the
t = 0 messages with running = false. Once running, every scan opens a control tick: `awaiting`
holds its stamp, and the tick closes on the first cmd_vel whose header stamp equals it (that
command is applied at the tick's time), or on `lockstep_timeout()` (a miss; the base then runs on
its last command under the watchdog, as if none came). A cmd_vel with any other stamp is applied
at once, as at real time, but closes nothing: a late answer never releases a later tick.
A plain Twist (`--cmd-vel-type twist`) carries no stamp: it closes the open tick whatever it
answers, which is why the controller sends each scan's Twist once (services/controller/node.py);
a Twist that came before time started answered scan(0), the only scan an idle sim sends, so tick 0
then opens already answered.
"""
from __future__ import annotations

import math

import numpy as np

from wolfnav.schemas import messages as m
from wolfnav.schemas.codec import Preencoded, msg_class
from wolfnav.sim2d.obstacle_markers import ObstacleMarkers
from wolfnav.sim2d.world import Sim

SimStatus = msg_class("wolfnav_msgs/msg/SimStatus")

ODOM_PERIOD_S = 0.02  # 50 Hz
OBSTACLES_PERIOD_S = 0.1  # 10 Hz
WARN = 30  # rcl_interfaces/Log level


def _every(period_s: float, step_s: float) -> int:
    """A period as a whole number of physics steps (at least one)."""
    return max(1, int(round(period_s / step_s)))


class SimHandler:
    """One Sim behind the bus: see the module docstring for what goes out when."""

    def __init__(self, sim: Sim, *, lockstep: bool = False, name: str = "sim",
                 dropped_commands=lambda: 0, odom_period_s: float = ODOM_PERIOD_S,
                 obstacles_period_s: float = OBSTACLES_PERIOD_S,
                 lidar_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        """dropped_commands: a callable giving the cmd_vel payloads the bus dropped (NaN/inf,
        garbage), added to the base's own ignored commands in sim/status.ignored_commands.
        lidar_pose: (x, y, yaw) of the laser frame in base_link, for tf_static (the robot
        description's; the centre, facing forward, is all the sim casts from yet)."""
        self.lidar_pose = tuple(float(v) for v in lidar_pose)
        self.sim = sim
        self.lockstep = lockstep
        self.name = name
        self.dropped_commands = dropped_commands
        self.odom_every = _every(odom_period_s, sim.step_s)
        self.scan_every = _every(sim.lidar.scan_period_s, sim.step_s)
        self.obstacles_every = _every(obstacles_period_s, sim.step_s)
        self.has_plan = False
        self.started = False
        self.awaiting: float | None = None  # stamp [s] of the tick waiting for its cmd_vel
        self._awaiting_ns: int | None = None
        self.lockstep_misses = 0
        self.commands = 0  # cmd_vel messages taken
        self.goal = tuple(sim.scenario.robot.goal)  # a goal_pose replaces the scenario's
        self._collisions_seen = 0
        self._scan_cache: tuple[int, np.ndarray] | None = None
        self._markers: ObstacleMarkers | None = None  # built on first use: it reads the codec
        self._static_sent = False
        self._early_twist = False  # a Twist came before start(): it answered scan(0)

    # --- inputs -------------------------------------------------------------------------------
    def on_message(self, key: str, msg) -> list:
        """Dispatch one decoded message by its bus key; returns messages to publish (none yet)."""
        if key == "cmd_vel":
            self.on_cmd_vel(msg)
        elif key == "plan":
            self.on_plan(msg)
        elif key == "goal_pose":
            self.on_goal_pose(msg)
        return []

    def on_cmd_vel(self, msg) -> bool:
        """Apply a TwistStamped or a Twist at the current sim time; True if it closed the open
        lockstep tick (a TwistStamped of the tick's stamp, or any Twist: it has no stamp)."""
        self.commands += 1
        tw = m.twist_of(msg)
        self.sim.set_command(tw.linear.x, tw.angular.z)
        stamp = getattr(msg, "header", None)
        if stamp is None and not self.started:
            self._early_twist = True
        if self._awaiting_ns is not None and (stamp is None or m.to_ns(stamp.stamp) == self._awaiting_ns):
            self.awaiting = self._awaiting_ns = None
            return True
        return False

    def on_plan(self, msg) -> None:
        """The first plan starts lockstep time (an empty path is no plan)."""
        if len(msg.poses) > 0:
            self.has_plan = True

    def on_goal_pose(self, msg) -> None:
        self.goal = m.pose_xyyaw(msg)[:2]

    def lockstep_timeout(self) -> list:
        """The open tick's cmd_vel did not come in time: count a miss, go on, say so on rosout."""
        if self.awaiting is None:
            return []
        t = self.awaiting
        self.lockstep_misses += 1
        self.awaiting = self._awaiting_ns = None
        return [self.log(f"lockstep: no cmd_vel for the scan at t = {t:.2f} s (miss {self.lockstep_misses})", t)]

    # --- state --------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.sim.t

    @property
    def ready(self) -> bool:
        """Time may run: always at real time; in lockstep once a plan exists."""
        return not self.lockstep or self.has_plan

    @property
    def running(self) -> bool:
        return self.started and self.ready

    def goal_reached(self) -> bool:
        return self.distance_to_goal_m() <= self.sim.scenario.robot.goal_tolerance_m

    def distance_to_goal_m(self) -> float:
        x, y, _ = self.sim.pose
        return math.hypot(x - self.goal[0], y - self.goal[1])

    # --- outputs ------------------------------------------------------------------------------
    def idle(self) -> list:
        """Lockstep, before the first plan: every t-stamped message at the current instant,
        running = false, so that a late planner still learns the start pose."""
        return self._instant(odom=True, scan=True, obstacles=True)

    def start(self) -> list:
        """Time begins: the messages at the current instant (t = 0); in lockstep this is tick 0."""
        if not self.ready:
            raise RuntimeError("lockstep time starts only once a plan exists")
        self.started = True
        out = self._instant(odom=True, scan=True, obstacles=True)
        if self._early_twist:
            self.awaiting = self._awaiting_ns = None
        return out

    def step(self) -> list:
        """One physics step, then what is due at the new instant (see the module docstring)."""
        if not self.running:
            raise RuntimeError("step() before start()")
        if self.awaiting is not None:
            raise RuntimeError(f"lockstep tick {self.awaiting:.2f} s is still waiting for its cmd_vel")
        self.sim.step()
        k = self.sim.steps
        out = self._collision_logs()
        scan = k % self.scan_every == 0
        out += self._instant(odom=scan or k % self.odom_every == 0, scan=scan,
                             obstacles=k % self.obstacles_every == 0)
        return out

    def _collision_logs(self) -> list:
        new = self.sim.collisions[self._collisions_seen:]
        self._collisions_seen += len(new)
        return [self.log(f"collision with {_what(c.other)} at t = {c.t:.2f} s", c.t) for c in new]

    def log(self, text: str, t_s: float | None = None, level: int = WARN) -> tuple:
        """A rosout message stamped with sim time (now unless t_s is given)."""
        return "rosout", m.log(self.sim.t if t_s is None else t_s, self.name, text, level)

    def _instant(self, odom: bool, scan: bool, obstacles: bool) -> list:
        t = self.sim.t
        out = []
        if not self._static_sent:
            self._static_sent = True
            out.append(("tf_static", self.tf_static_msg()))
        if odom:
            out += [("clock", m.clock(t)), ("odom", self.odom_msg()), ("tf", self.tf_msg())]
        if obstacles:
            out.append(("sim/obstacles", self.obstacles_msg()))
        if scan:
            out += [("scan", self.scan_msg()), ("sim/status", self.status_msg())]
            if self.lockstep and self.running:
                self._awaiting_ns = m.to_ns(m.to_time(t))
                self.awaiting = t
        return out

    def odom_msg(self):
        x, y, th = self.sim.pose
        v, w = self.sim.velocity
        return m.odometry(self.sim.t, x, y, th, v, w)

    def tf_msg(self):
        """odom -> base_link: the pose odom reports, at its stamp (what RViz and Nav2 place frames by)."""
        x, y, th = self.sim.pose
        return m.tf_message([m.transform_stamped(self.sim.t, "odom", "base_link", x, y, th)])

    def tf_static_msg(self):
        """base_link -> laser, the lidar's mount on the base (`lidar_pose`)."""
        x, y, yaw = self.lidar_pose
        return m.tf_message([m.transform_stamped(self.sim.t, "base_link", "laser", x, y, yaw)])

    def scan_ranges(self) -> np.ndarray:
        """The ranges at the current step, computed once (lidar noise draws stay one per step,
        however often the idle phase republishes t = 0)."""
        if self._scan_cache is None or self._scan_cache[0] != self.sim.steps:
            self._scan_cache = (self.sim.steps, self.sim.scan())
        return self._scan_cache[1]

    def scan_msg(self):
        lid = self.sim.lidar
        # The core already follows REP 117: +inf no return, -inf closer than range_min.
        return m.laser_scan(self.sim.t, self.scan_ranges(), lid.angle_min_rad, lid.angle_increment_rad,
                            lid.range_min_m, lid.range_max_m, lid.scan_period_s)

    def obstacles_msg(self):
        """Ground truth of every obstacle (sim/obstacles), its bytes written with numpy
        (wolfnav.sim2d.obstacle_markers: a 100,000-obstacle world took 8 s a message the codec's way)."""
        if self._markers is None:
            self._markers = ObstacleMarkers(self.sim.scenario.obstacles)
        payload = self._markers.payload(self.sim.t, self.sim.positions())
        return Preencoded("visualization_msgs/msg/MarkerArray", payload)

    def status_msg(self):
        sim = self.sim
        cols = sim.collisions
        d = self.distance_to_goal_m()
        return SimStatus(
            header=m.header(sim.t, "odom"),
            collisions=len(cols),
            last_contact=str(cols[-1].other) if cols else "",
            goal_reached=d <= sim.scenario.robot.goal_tolerance_m,
            distance_to_goal_m=d,
            clearance_m=sim.clearance_m(),
            ignored_commands=sim.base.ignored_commands + int(self.dropped_commands()),
            lockstep_misses=self.lockstep_misses,
            watchdog_active=sim.base.watchdog_active(sim.t),
            running=self.running,
        )


def _what(other: int | str) -> str:
    return "the wall" if other == "wall" else f"obstacle {other}"


__all__ = ["SimHandler", "ODOM_PERIOD_S", "OBSTACLES_PERIOD_S"]
