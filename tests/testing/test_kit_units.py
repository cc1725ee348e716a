"""The kit's verdicts and replay comparison on the project's recording, without processes."""
from __future__ import annotations

import dataclasses

import pytest

from wolfnav.logs.reader import Message, read_log
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from wolfnav.testing import (assert_clearance, assert_no_contact, assert_path_length, assert_reached, compare,
                             first_difference, verdict)
from tests.procs import REPO

LOG = read_log(REPO / "tests" / "data" / "paper-s1.mcap")  # reaches the goal at t = 14.7 s, no contact


@pytest.fixture(scope="module")
def clean():
    """LOG's verdict, judged once for the tests here (1.5 s)."""
    return verdict(LOG)


def test_verdicts_of_a_clean_run_and_what_a_late_or_touching_one_says(clean):
    v = assert_reached(clean, within_s=20)
    assert v.reached and 10 < v.time_s < 20 and v.contacts == [] and v.path_length_m > 14
    assert_no_contact(v)
    with pytest.raises(AssertionError, match=r"reached in 1\d\.\d\d s of sim time.*later than within_s=5"):
        assert_reached(v, within_s=5)
    line = m.log(5.0, "sim", "collision with obstacle 3 at t = 5.00 s", 30)
    t_ns = LOG.messages[len(LOG.messages) // 3].log_time_ns
    hit = dataclasses.replace(LOG, messages=LOG.messages + [
        Message("rosout", "rcl_interfaces/msg/Log", codec.encode("rcl_interfaces/msg/Log", line), t_ns, t_ns)])
    touched = verdict(hit)
    assert touched.contacts == [(5.0, 3)]
    with pytest.raises(AssertionError, match=r"contact with obstacle 3 at t = 5\.00 s, robot at \d\.\d\d m/s"):
        assert_no_contact(touched)


def _cmd(t: float, v: float, w: float):
    return ("cmd_vel", m.twist_stamped(t, v, w))


def test_compare_pairs_by_stamp_and_names_the_first_field_that_differs():
    rec = [_cmd(0.1, 0.5, 0.1), _cmd(0.2, 0.5, 0.2), _cmd(0.3, 0.5, 0.3)]
    same = compare(rec, list(reversed(rec)))
    assert same.ok and same.compared == {"cmd_vel": 3}
    off = [_cmd(0.1, 0.5, 0.1), _cmd(0.2, 0.5, 0.2 + 1e-7), _cmd(0.3, 0.6, 0.3)]
    r = compare(rec, off)
    assert r.divergences == 2 and str(r.divergence).startswith("cmd_vel at t = 0.200 s: twist.angular.z recorded 0.2")
    r = compare(rec, off, tolerance={"twist.angular": 1e-6})
    assert str(r.divergence).startswith("cmd_vel at t = 0.300 s: twist.linear.x recorded 0.5, replayed 0.6")
    assert compare(rec, off, tolerance=0.2).ok
    missing = compare(rec, rec[:2])
    assert "cmd_vel at t = 0.300 s: recorded but not replayed" in str(missing.divergence)
    assert not compare(rec, rec[:2], by="order").ok


def test_first_difference_reaches_into_arrays():
    scan = LOG.decoded("scan")[0][1]
    other = dataclasses.replace(scan, ranges=scan.ranges.copy())
    other.ranges[7] += 0.5
    path, a, b = first_difference(scan, other)
    assert path == "ranges[7]" and b == pytest.approx(a + 0.5)
    assert first_difference(scan, other, {"ranges": 0.6}) is None


def test_clearance_and_path_length_verdicts_and_what_they_say_when_they_fail(clean):
    v = clean  # least clearance 0.097 m, path 14.52 m
    assert assert_clearance(v, at_least_m=0.05) is v and assert_path_length(v, at_most_m=20) is v
    with pytest.raises(AssertionError, match=r"^least clearance 0\.097 m, under at_least_m=0\.2: reached in "
                                             r"14\.68 s of sim time, path 14\.52 m, least clearance 0\.097 m"):
        assert_clearance(v, at_least_m=0.2)
    with pytest.raises(AssertionError, match=r"^path 14\.52 m, over at_most_m=12\.5: reached in 14\.68 s"):
        assert_path_length(v, at_most_m=12.5)
    with pytest.raises(AssertionError, match=r"^no clearance to judge \(no odom or no sim/obstacles\): .*"
                                             r"least clearance n/a"):
        assert_clearance(dataclasses.replace(v, min_clearance_m=None), at_least_m=0.0)
