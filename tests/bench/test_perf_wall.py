"""The `wall` perf part's measuring, on a process that does nothing (the real rows start whole
`wolfnav run` and `wolfnav plan` processes: too dear for the suite)."""
import sys

from wolfnav.bench import perf, perf_wall


def test_median_wall_times_each_fresh_process_and_keeps_its_output():
    wall, results = perf_wall.median_wall([sys.executable, "-c", "print('out')"], runs=3)
    assert wall > 0
    assert [r.stdout.strip() for r in results] == ["out"] * 3
    assert all(r.returncode == 0 for r in results)


def test_wall_is_a_perf_part():
    assert "wall" in perf.parts()
