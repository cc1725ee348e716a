"""The process graph as data: which services a run starts, with which arguments, in which order,
how each is known to be ready, restarted and what it writes (a TOML launch file, docs/graph.md).

TOML because the standard library reads it (tomllib, no new dependency) and the scenarios already
are TOML; a graph is a short list of tables, which TOML's `[[node]]` says plainly.

    graph = load_graph(path)                  # validated; InputError names file, field, reason
    nodes = graph.instantiate(variables)      # ${...} filled; nodes whose `when` is empty left out
    node.argv()                               # ["planner", "--planner", "gsgwo", ...]
    node.argv(output=next_part)               # the same node writing its declared output elsewhere

Substitution: `${name}` inside a string is replaced by the variable's text; an argument that is
exactly `${name}` of a list variable is replaced by the list's items (none for an empty list), so
flags that are present or not (`--lockstep`) need no conditionals in the file.
"""
from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from wolfnav.errors import InputError

DEFAULT_GRAPH = "default.toml"  # in wolfnav/launcher/graphs/, shipped as package data
_VAR = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")
RESTART_POLICIES = ("on-failure", "never")
STARTS = ("before_goal", "after_goal")
_NODE_KEYS = {"name", "command", "args", "namespace", "when", "start", "ready", "ready_as", "restart",
              "max_restarts", "backoff_s", "output", "stop", "note"}
RUN_WIDE_OPTION = "--ros-discovery"  # one value for every node of a run (docs/graph.md)


def shipped_graphs() -> dict[str, Path]:
    """Packaged graph files by stem (default, two-robots, ...)."""
    folder = resources.files("wolfnav.launcher") / "graphs"
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir() if str(p).endswith(".toml")}


def resolve_graph(ref: str | None) -> Path:
    """A graph file path, or the stem of a packaged one (`two-robots`); None is the default graph."""
    if ref is None:
        return shipped_graphs()[Path(DEFAULT_GRAPH).stem]
    p = Path(ref)
    if p.exists() or p.suffix:
        return p
    shipped = shipped_graphs()
    if ref in shipped:
        return shipped[ref]
    raise InputError(f"no such graph file or packaged graph (packaged: {', '.join(sorted(shipped))})",
                     source=ref, field="--graph")


@dataclass
class RobotSpec:
    """One robot the launcher referees: its key namespace and the scenario it drives."""
    namespace: str
    scenario: str


@dataclass
class NodeSpec:
    """One service process of the graph, its arguments still templates until `argv` is called."""
    name: str
    command: str
    args: list[str]
    namespace: str = ""
    when: str = "1"
    start: str = "before_goal"  # after_goal: once every other node is alive and the goal is out
    ready: str = "alive"        # liveliness token wolfnav/alive/<ready_as> in the node's namespace
    ready_as: str = ""          # the service name of that token (default: the command)
    restart: str = "on-failure"
    max_restarts: int = 3
    backoff_s: float = 0.5      # doubled after every restart
    output: str = ""            # the file the node writes (a restart writes the next part)
    stop: str = "with_others"   # last: stopped after everyone else, so it hears all they said
    note: str = ""
    variables: dict = field(default_factory=dict, repr=False)
    source: str = ""
    # A node that is not a wolfnav service: `command` is then an executable and argv() its whole
    # command line. Graph files cannot say so (compose.yaml has no image for it); wolfnav.testing
    # puts a user's own node into a graph this way.
    foreign: bool = False

    def argv(self, output: str | None = None) -> list[str]:
        """The subcommand and its arguments, filled in; `output` replaces the declared output."""
        values = dict(self.variables)
        values["output"] = self.output if output is None else output
        out = [self.command]
        for i, a in enumerate(self.args):
            out += _expand(a, values, self.source, f"node {self.name}: args[{i}]")
        return out


@dataclass
class Graph:
    source: str
    name: str
    description: str
    robots: list[dict]
    nodes: list[dict]

    def instantiate(self, variables: dict) -> tuple[list[RobotSpec], list[NodeSpec]]:
        """Robots and enabled nodes with every ${...} (but the args) filled from `variables`."""
        def text(value, where):
            return _expand_text(value, variables, self.source, where)

        robots = [RobotSpec(namespace=text(r.get("namespace", "${namespace}"), f"robot[{i}].namespace").strip("/"),
                            scenario=text(r.get("scenario", "${scenario}"), f"robot[{i}].scenario"))
                  for i, r in enumerate(self.robots)]
        nodes = []
        for i, n in enumerate(self.nodes):
            where = f"node[{i}]"
            if not text(n.get("when", "1"), where + ".when"):
                continue
            output = text(n.get("output", ""), where + ".output")
            spec = NodeSpec(
                name=n["name"], command=n["command"], args=list(n.get("args", [])),
                namespace=text(n.get("namespace", "${namespace}"), where + ".namespace").strip("/"),
                start=n.get("start", "before_goal"), ready=n.get("ready", "alive"),
                ready_as=n.get("ready_as", n["command"]), restart=n.get("restart", "on-failure"),
                max_restarts=int(n.get("max_restarts", 3)), backoff_s=float(n.get("backoff_s", 0.5)),
                output=output, stop=n.get("stop", "with_others"), note=n.get("note", ""),
                variables=dict(variables, output=output), source=self.source)
            spec.argv()  # every variable known: a typo in a graph fails before anything starts
            nodes.append(spec)
        return robots, nodes


def load_graph(path: str | Path) -> Graph:
    """Read and validate a graph file; InputError(source, field, reason) on anything wrong."""
    src = str(path)
    try:
        doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", source=src, field="--graph") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"not a TOML graph: {exc}", source=src) from None
    from wolfnav.cli import COMMANDS  # the one list of subcommands

    head = doc.get("graph", {})
    robots = doc.get("robot", [{}])
    nodes = doc.get("node")
    if not isinstance(nodes, list) or not nodes:
        raise InputError("a graph needs at least one [[node]]", source=src, field="node")
    if not isinstance(robots, list) or not robots:
        raise InputError("a graph needs at least one [[robot]] (or none, for the default one)", source=src, field="robot")
    for i, r in enumerate(robots):
        unknown = set(r) - {"namespace", "scenario"}
        if unknown:
            raise InputError(f"unknown keys {sorted(unknown)}", source=src, field=f"robot[{i}]")
    names = set()
    for i, n in enumerate(nodes):
        where = f"node[{i}]"
        unknown = set(n) - _NODE_KEYS
        if unknown:
            raise InputError(f"unknown keys {sorted(unknown)} (known: {', '.join(sorted(_NODE_KEYS))})",
                             source=src, field=where)
        name, command = n.get("name"), n.get("command")
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name or ""):
            raise InputError("needs a name of letters, digits, '.', '_' or '-'", source=src, field=where + ".name")
        if name in names:
            raise InputError(f"node name {name!r} used twice", source=src, field=where + ".name")
        names.add(name)
        if command not in COMMANDS or command in ("run", "compose"):
            raise InputError(f"{command!r} is not a wolfnav service command", source=src, field=where + ".command")
        args = n.get("args", [])
        if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
            raise InputError("must be a list of strings", source=src, field=where + ".args")
        _refuse_run_wide_option(args, src, where)
        for key, allowed in (("restart", RESTART_POLICIES), ("start", STARTS), ("ready", ("alive",)),
                             ("stop", ("with_others", "last"))):
            if key in n and n[key] not in allowed:
                raise InputError(f"must be one of {', '.join(allowed)}, not {n[key]!r}", source=src, field=f"{where}.{key}")
        if not isinstance(n.get("max_restarts", 0), int) or n.get("max_restarts", 0) < 0:
            raise InputError("must be a whole number >= 0", source=src, field=where + ".max_restarts")
        b = n.get("backoff_s", 0.5)
        if not isinstance(b, (int, float)) or not (0 < b < 3600):
            raise InputError("must be a number of seconds in (0, 3600)", source=src, field=where + ".backoff_s")
    return Graph(src, head.get("name", Path(path).stem), head.get("description", ""), robots, nodes)


def _refuse_run_wide_option(args: list[str], src: str, where: str) -> None:
    """--ros-discovery in one node's args would split the graph, half of it on rmw_zenoh's keys
    and half on the bare ones. argparse takes abbreviations, so `--ros-disc` counts too (`--ro`
    does not: it is also --robot-radius)."""
    for i, a in enumerate(args):
        opt = a.split("=", 1)[0]
        if opt.startswith("--ros") and RUN_WIDE_OPTION.startswith(opt):
            raise InputError(f"{RUN_WIDE_OPTION} is one setting for the whole run, not a node's: give it to "
                             f"`wolfnav run {RUN_WIDE_OPTION}` (or WOLFNAV_ROS_DISCOVERY)",
                             source=src, field=f"{where}.args[{i}]")


def _expand_text(value, variables: dict, source: str, where: str) -> str:
    if not isinstance(value, str):
        raise InputError("must be a string", source=source, field=where)

    def sub(mt):
        name = mt.group(1)
        if name not in variables:
            raise InputError(f"unknown variable ${{{name}}} (known: {', '.join(sorted(variables))})",
                             source=source, field=where)
        v = variables[name]
        if isinstance(v, list):
            raise InputError(f"${{{name}}} is a list: it can only stand alone as one argument",
                             source=source, field=where)
        return str(v)

    return _VAR.sub(sub, value)


def _expand(arg: str, variables: dict, source: str, where: str) -> list[str]:
    whole = _VAR.fullmatch(arg)
    if whole and isinstance(variables.get(whole.group(1)), list):
        return [str(x) for x in variables[whole.group(1)]]
    return [_expand_text(arg, variables, source, where)]
