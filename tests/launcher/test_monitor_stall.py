"""The run monitor's stall rule, fed sim/status messages and wall times by hand (no processes)."""
from wolfnav.launcher.monitor import RunMonitor
from wolfnav.schemas import messages as m
from wolfnav.schemas.codec import msg_class

SimStatus = msg_class("wolfnav_msgs/msg/SimStatus")


def status(t: float, misses: int = 0, running: bool = True):
    return SimStatus(header=m.header(t, "odom"), collisions=0, last_contact="", goal_reached=False,
                     distance_to_goal_m=5.0, clearance_m=1.0, ignored_commands=0, lockstep_misses=misses,
                     watchdog_active=False, running=running)


def monitor() -> RunMonitor:
    return RunMonitor(goal=(10.0, 10.0), goal_tolerance_m=0.25, timeout_s=120.0, stall_wall_s=20.0)


def test_answered_ticks_are_progress_however_slow():
    mon = monitor()
    for i in range(1, 60):
        mon.on_sim_status(status(0.1 * i))
        mon.check_stall(15.0 * i)  # 15 s of wall per tick: slow, yet each tick was answered
    assert not mon.outcome.done


def test_ticks_that_only_time_out_are_no_progress():
    mon = monitor()
    mon.on_sim_status(status(1.0))
    mon.check_stall(0.0)
    for i in range(1, 12):  # one tick per 2 s lockstep timeout, each a miss
        mon.on_sim_status(status(1.0 + 0.1 * i, misses=i))
        mon.check_stall(2.0 * i)
    assert mon.outcome.done and not mon.outcome.reached
    assert mon.outcome.reason.startswith("stalled: lockstep ticks unanswered")
    assert "t = 1.00 s to 2.10 s" in mon.outcome.reason and "controller" in mon.outcome.reason


def test_sim_time_that_stops_or_never_starts_ends_the_run_with_the_reason():
    mon = monitor()
    mon.on_sim_status(status(3.0))
    mon.check_stall(100.0)
    mon.on_sim_status(status(3.0))  # the same instant again: no progress
    mon.check_stall(110.0)
    assert not mon.outcome.done
    mon.check_stall(121.0)
    assert mon.outcome.reason == "stalled: sim time stuck at t = 3.00 s for 21 s of wall time"

    idle = monitor()
    for wall in range(0, 25):
        idle.on_sim_status(status(0.0, running=False))  # lockstep before the first plan
        idle.check_stall(float(wall))
    assert idle.outcome.reason.startswith("stalled: sim time did not start")
