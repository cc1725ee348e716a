"""The run's figure, like the paper's: map, obstacles, global plan(s), driven trajectory (matplotlib, Agg).

Static obstacles (a marker that never moves over the log) are drawn as their shapes; moving ones
as their track (dashed) with their last position as the shape. Every plan is drawn thin, the last
one bold; the trajectory is the odom positions. The title is the scenario's name (not the path the
launcher recorded), and the legend names every kind of thing drawn, obstacles included.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

from wolfnav.schemas import messages as m  # noqa: E402
from wolfnav.logs.reader import Log  # noqa: E402
from wolfnav.report.metrics import CUBE, CYLINDER  # noqa: E402

MOVED_EPS_M = 1e-6
MAP_VMAX = 1.6  # occupied cells mid-grey, so the obstacles drawn on them stay visible


def _shape(mk, **style):
    x, y, yaw = m.pose_xyyaw(mk.pose)
    if mk.type == CYLINDER:
        return patches.Circle((x, y), 0.5 * mk.scale.x, **style)
    if mk.type == CUBE:
        w, h = mk.scale.x, mk.scale.y
        c, s = math.cos(yaw), math.sin(yaw)
        corner = (x - 0.5 * (w * c - h * s), y - 0.5 * (w * s + h * c))
        return patches.Rectangle(corner, w, h, angle=math.degrees(yaw), **style)
    return None


def obstacle_tracks(log: Log) -> dict[int, tuple[np.ndarray, object]]:
    """marker id -> ((n, 2) positions over the log, last marker)."""
    tracks: dict[int, list] = {}
    last: dict[int, object] = {}
    for _, arr in log.decoded("sim/obstacles"):
        for mk in arr.markers:
            tracks.setdefault(mk.id, []).append((mk.pose.position.x, mk.pose.position.y))
            last[mk.id] = mk
    return {i: (np.array(tracks[i], float), last[i]) for i in tracks}


def scenario_label(log: Log) -> str:
    """The scenario's name for a title: the launcher records the scenario file's full path, and a
    packaged scenario's file is named after it; a log without the metadata is named by its file."""
    ref = log.meta.get("scenario", "")
    if not ref:
        return Path(log.path).stem
    return Path(ref).stem if ref.endswith(".toml") else ref


def plot_run(log: Log, path: str, metrics: dict | None = None) -> None:
    fig = draw_run(log, metrics)
    fig.savefig(path)
    plt.close(fig)


def draw_run(log: Log, metrics: dict | None = None):
    """The figure (matplotlib Figure, one Axes) of plot_run, for callers that save or inspect it."""
    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    kinds = set()  # which obstacle kinds were drawn, for the legend
    maps = [msg for _, msg in log.decoded("map")]
    if maps:
        data, res, (ox, oy) = m.grid_arrays(maps[-1])
        occ = np.where(data < 0, 0.5, np.clip(data, 0, 100) / 100.0)
        ax.imshow(occ, origin="lower", cmap="Greys", vmin=0, vmax=MAP_VMAX, interpolation="nearest",
                  extent=(ox, ox + res * data.shape[1], oy, oy + res * data.shape[0]))
    for i, (xy, mk) in sorted(obstacle_tracks(log).items()):
        moving = len(xy) > 1 and np.ptp(xy, axis=0).max() > MOVED_EPS_M
        color = "tab:orange" if moving else "dimgray"
        shape = _shape(mk, facecolor=color, edgecolor="black", alpha=0.8 if moving else 0.9, lw=0.8)
        if shape is not None:
            ax.add_patch(shape)
            kinds.add("moving" if moving else "static")
        if moving:
            ax.plot(xy[:, 0], xy[:, 1], "--", color=color, lw=1.0)
    plans = [m.path_xy(msg) for _, msg in log.decoded("plan")]
    for k, p in enumerate(plans):
        last = k == len(plans) - 1
        label = "global plan" if last else ("earlier plans" if k == 0 else None)
        ax.plot(p[:, 0], p[:, 1], "-o" if last else "-", color="tab:blue", lw=1.8 if last else 0.7,
                ms=3, alpha=1.0 if last else 0.4, label=label)
    odom = [m.odom_state(msg)[:2] for _, msg in log.decoded("odom")]
    if odom:
        xy = np.array(odom)
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red", lw=1.6, label="trajectory")
        ax.plot(*xy[0], "s", color="tab:green", ms=7, label="start")
    goals = [m.pose_xyyaw(msg)[:2] for _, msg in log.decoded("goal_pose")]
    if goals:
        ax.plot(*goals[-1], "*", color="gold", mec="black", ms=14, label="goal")
    title = scenario_label(log)
    if metrics:
        title += (f"  reached={metrics['reached']}  t={_fmt(metrics['time_s'])} s  "
                  f"L={_fmt(metrics['path_length_m'])} m  collisions={metrics['collisions']}")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(handles=_legend_handles(ax, kinds, bool(maps)), loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def _legend_handles(ax, kinds: set[str], has_map: bool) -> list:
    """The plotted lines' handles plus proxies for the patches and the map image, which carry no label."""
    handles, _ = ax.get_legend_handles_labels()
    if "static" in kinds:
        handles.append(patches.Patch(facecolor="dimgray", edgecolor="black", label="static obstacle"))
    if "moving" in kinds:
        handles.append(patches.Patch(facecolor="tab:orange", edgecolor="black",
                                     label="moving obstacle (last position)"))
        handles.append(Line2D([], [], ls="--", color="tab:orange", lw=1.0, label="moving obstacle track"))
    if has_map:
        handles.append(patches.Patch(facecolor=plt.get_cmap("Greys")(1 / MAP_VMAX), label="occupied (map)"))
    return handles


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.2f}"
