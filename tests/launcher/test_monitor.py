"""The launcher's referee (wolfnav.launcher.monitor.RunMonitor), fed messages directly."""
import math

from wolfnav.launcher.monitor import RunMonitor
from wolfnav.schemas import messages as m
from wolfnav.schemas.codec import msg_class

SimStatus = msg_class("wolfnav_msgs/msg/SimStatus")
GOAL, TOL = (10.0, 0.0), 0.25


def status(t, reached=False, collisions=0):
    return SimStatus(header=m.header(t), collisions=collisions, last_contact="3" if collisions else "",
                     goal_reached=reached, distance_to_goal_m=0.0, clearance_m=1.0, ignored_commands=0,
                     lockstep_misses=0, watchdog_active=False, running=True)


def drive(n=501, speed=1.0):
    """odom(t) and, every fifth, status(t) of a robot driving along x at `speed` to (10, 0)."""
    out = []
    for k in range(n):
        t = 0.02 * k
        x = min(speed * t, GOAL[0])
        out.append(("odom", m.odometry(t, x, 0.0, 0.0, speed, 0.0)))
        if k % 5 == 0:
            out.append(("sim/status", status(t, reached=GOAL[0] - x <= TOL)))
    return out


def monitor():
    return RunMonitor(goal=GOAL, goal_tolerance_m=TOL, timeout_s=120.0)


def feed(mon, msgs):
    """Hand msgs over as the launcher does, until the run is over."""
    for key, msg in msgs:
        if mon.outcome.done:
            break
        {"odom": mon.on_odom, "sim/status": mon.on_sim_status}[key](msg)
    return mon


def test_a_goal_claim_with_the_robot_far_from_the_goal_is_ignored():
    """Issue 18 item 4: a sim/status saying goal_reached does not end the run as a success while
    the ground-truth pose of its stamp is 9.67 m from the goal."""
    mon = monitor()
    feed(mon, [("odom", m.odometry(0.66, 0.33, 0.0, 0.0, 0.5, 0.0)), ("sim/status", status(0.66, reached=True))])
    assert not mon.outcome.done and mon.rejected_goal_claims == 1
    assert "9.67 m from the goal" in mon.notes[0]
    feed(mon, drive())
    assert mon.outcome.done and mon.outcome.reached and mon.t_goal == 0.02 * 490
    s = mon.summary(None)
    assert s["reached"] and s["rejected_goal_claims"] == 1


def test_a_claim_waits_for_the_odom_of_its_stamp():
    mon = monitor()
    feed(mon, [("odom", m.odometry(0.0, 9.5, 0.0, 0.0, 0.5, 0.0)), ("sim/status", status(0.1, reached=True))])
    assert mon.pending and not mon.outcome.done
    mon.on_odom(m.odometry(0.1, 9.9, 0.0, 0.0, 0.5, 0.0))
    assert mon.outcome.done and mon.outcome.reached


def test_settle_judges_a_waiting_claim_on_the_latest_pose():
    mon = monitor()
    feed(mon, [("odom", m.odometry(0.0, 5.0, 0.0, 0.0, 0.5, 0.0)), ("sim/status", status(0.1, reached=True))])
    mon.settle()
    assert not mon.outcome.done and mon.rejected_goal_claims == 1
    mon2 = monitor()
    feed(mon2, [("odom", m.odometry(0.0, 9.9, 0.0, 0.0, 0.5, 0.0)), ("sim/status", status(0.1, collisions=1))])
    mon2.settle()
    assert mon2.outcome.done and not mon2.outcome.reached and "collision" in mon2.outcome.reason


def test_path_length_does_not_depend_on_which_key_arrived_first():
    """Issue 18 item 10: identical lockstep runs gave 15.266 and 15.312 m: the deciding
    sim/status(t) overtook up to five odoms of stamps <= t on the way to the launcher."""
    in_order = feed(monitor(), drive())
    msgs = drive()
    # every status moved ahead of the five odoms before it
    overtaken = []
    for key, msg in msgs:
        if key == "sim/status":
            k = len(overtaken)
            while k > 0 and overtaken[k - 1][0] == "odom" and len(overtaken) - k < 5:
                k -= 1
            overtaken.insert(k, (key, msg))
        else:
            overtaken.append((key, msg))
    late = feed(monitor(), overtaken)
    assert in_order.outcome.reached and late.outcome.reached
    assert math.isclose(in_order.path_length_m, 9.8, abs_tol=1e-9)
    assert late.summary(None) == in_order.summary(None)


def test_odom_after_the_deciding_stamp_and_repeats_do_not_count():
    msgs = drive(n=520)
    mon = monitor()
    for key, msg in msgs:  # everything, also what came after the goal
        feed(mon, [(key, msg)] * (2 if key == "odom" else 1))  # odoms twice: republished copies
    assert mon.outcome.reached
    assert mon.path_length_m == feed(monitor(), drive()).path_length_m
