"""The kit leaves nothing behind: a test that fails while its launch runs, and one interrupted
(KeyboardInterrupt) inside a `with Launch(...)`, in a pytest run of their own; afterwards no
process of either launch is left, the children of a user's node (its process group) included.
The failing test first replays a recording through its launch's live controller (replay_live),
which must answer with the recorded commands: one launch serves both checks. The controller runs
with --lockstep, as in the recorded run: a scan then waits for its plan, which a latched key may
deliver after a plain one (without it, CI once saw the first scan answered with no plan yet)."""
import json
import os
import subprocess
import sys
import textwrap

import pytest

from wolfnav.netutil import pid_running
from tests.procs import REPO

RECORDING = REPO / "examples" / "testing" / "data" / "paper-s1-4s.mcap"  # 41 scans of paper-s1

pytestmark = pytest.mark.process

# A user's node: holds its liveliness token and starts a child of its own, as a real one might,
# one that ignores SIGINT and so outlives the node's stop (CI once saw a child left behind).
NODE = textwrap.dedent("""
    import json, os, subprocess, sys, threading, zenoh
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([os.environ["WOLFNAV_CONNECT"]]))
    child = subprocess.Popen([sys.executable, "-c",
                              "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); time.sleep(600)"])
    with open(sys.argv[1], "w") as f:
        f.write(str(child.pid))
    with zenoh.open(conf) as s:
        token = s.liveliness().declare_token("wolfnav/alive/helper")
        threading.Event().wait()
""")

INNER = textwrap.dedent("""
    import json, os, sys
    from pathlib import Path
    from wolfnav.testing import Launch, UserNode

    from wolfnav.logs.reader import read_log
    from wolfnav.testing import compare, replay_live

    OUT = Path(os.environ["KIT_OUT"])
    GRAPH = OUT / "one-node.toml"
    GRAPH.write_text('[[node]]\\nname = "controller"\\ncommand = "controller"\\nargs = ["--scenario", "${scenario}", "${lockstep}"]\\n')

    def save(name, run):
        (OUT / name).write_text(json.dumps(list(run.pids.values())))

    def test_fails_while_its_launch_runs(wolfnav_launch):
        run = wolfnav_launch("paper-s1", graph=str(GRAPH), record=False,
                             nodes={"helper": [sys.executable, str(OUT / "node.py"), str(OUT / "child1")]})
        save("fail.json", run)
        log = read_log(os.environ["KIT_LOG"])
        out = replay_live(run.bus, log, ("odom", "scan", "plan", "goal_pose"), ("cmd_vel",))
        result = compare([(m.key, msg) for m, msg in log.decoded("cmd_vel")], out)
        (OUT / "replay.json").write_text(json.dumps([result.compared, str(result.divergence)]))
        assert False, "fails on purpose"

    def test_interrupted_inside_a_launch(tmp_path):
        from wolfnav.netutil import pid_running
        before = json.loads((OUT / "fail.json").read_text()) + [int((OUT / "child1").read_text())]
        # gone already during the session, not only once this process is
        (OUT / "after-fail.json").write_text(json.dumps([p for p in before if pid_running(p)]))
        with Launch("paper-s1", graph=str(GRAPH), record=False, workdir=tmp_path,
                    nodes={"controller": None,  # the helper alone
                           "helper": UserNode([sys.executable, str(OUT / "node.py"), str(OUT / "child2")])}) as run:
            save("interrupt.json", run)
            raise KeyboardInterrupt
""")


def test_no_process_is_left_after_a_failing_or_interrupted_test(tmp_path):
    (tmp_path / "node.py").write_text(NODE)
    (tmp_path / "test_inner.py").write_text(INNER)
    inner = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_inner.py"],
                           cwd=tmp_path, env={**os.environ, "KIT_OUT": str(tmp_path), "KIT_LOG": str(RECORDING)},
                           capture_output=True, text=True, timeout=240)
    out = inner.stdout + inner.stderr
    assert "fails on purpose" in out and "KeyboardInterrupt" in out, out[-3000:]
    assert "wolfnav launch 0: controller.log" in out, "the failure report shows the services' logs"
    pids = {}
    for name, child in (("fail.json", "child1"), ("interrupt.json", "child2")):
        assert (tmp_path / name).exists(), f"{name} missing: {out[-3000:]}"
        pids[name] = json.loads((tmp_path / name).read_text()) + [int((tmp_path / child).read_text())]
    assert json.loads((tmp_path / "replay.json").read_text()) == [{"cmd_vel": 41}, "None"], "live replay diverged"
    assert json.loads((tmp_path / "after-fail.json").read_text()) == [], "the failed test's processes outlived it"
    left = {name: [p for p in ps if pid_running(p)] for name, ps in pids.items()}
    assert not any(left.values()), f"processes left running: {left}"
