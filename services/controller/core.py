"""The local controller: DWA (Sec. 4) and IDWA (Sec. 5, 6) behind one interface.

    ctrl = make_controller("idwa")            # or "dwa", the paper's baseline
    out = ctrl.step(Input(stamp_s, pose, velocity, Scan.from_msg(scan_msg), goal, path))
    out.v, out.w, out.status, out.trajectory, out.critics

One step reads top to bottom in `Controller._plan`: the dynamic window (22, 23), samples, rollouts
(21), clearance from a local distance field over the lidar points, admissibility (24) and the
no-contact rule, then the critics' weighted, normalised costs (25) or (33), and the cheapest pair.
No middleware, no files, no clock: time is the input's stamps; the same inputs give the same output.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from wolfnav.controller import critics as cr
from wolfnav.controller import density, safety, tracking, window
from wolfnav.controller.config import ControllerConfig
from wolfnav.controller.fusion import GlobalPath, LocalGoals, goal_reached
from wolfnav.controller.recovery import ProgressMonitor, RotateRecovery, free_side


class Status(str, enum.Enum):
    OK = "ok"
    NO_ADMISSIBLE = "no_admissible"  # nothing in the window is safe: braking at the limits
    GOAL_REACHED = "goal_reached"
    NO_PLAN = "no_plan"  # no goal (dwa, idwa) or no global path (idwa)
    STALE_INPUT = "stale_input"  # scan or odometry older than stale_after_s: braking
    RECOVERING = "recovering"  # rotating in place after no progress; replan requested
    STUCK = "stuck"  # recoveries used up: braking, replan requested


@dataclass(frozen=True)
class Scan:
    """A sensor_msgs/LaserScan in the robot frame (REP 117: +inf = no return)."""

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    stamp_s: float

    @classmethod
    def from_msg(cls, msg, stamp_s: float | None = None) -> "Scan":
        """From any LaserScan-shaped object (rosbags, rclpy, our codec): header.stamp sec/nanosec."""
        if stamp_s is None:
            stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        return cls(np.asarray(msg.ranges, dtype=float), float(msg.angle_min), float(msg.angle_increment),
                   float(msg.range_min), float(msg.range_max), float(stamp_s))


@dataclass(frozen=True)
class Input:
    """One control step's input."""

    stamp_s: float  # this step's time (the scan's stamp, answered on cmd_vel)
    pose: tuple[float, float, float]  # x, y (m), θ (rad) in odom
    velocity: tuple[float, float]  # v (m/s), ω (rad/s) from odometry
    scan: Scan
    goal: tuple[float, float] | None = None  # None: the path's last waypoint
    path: Sequence[tuple[float, float]] | np.ndarray | None = None  # key nodes start→goal (idwa)
    odom_stamp_s: float | None = None  # None: same as stamp_s


@dataclass(frozen=True)
class CriticScore:
    raw: float  # the critic's own cost of the winner
    normalised: float  # in [0, 1] over the admissible candidates
    weight: float  # the weight this step (ξ for adaptive_speed)
    weighted: float  # weight · normalised, its share of the total


@dataclass
class Output:
    stamp_s: float
    status: Status
    v: float  # m/s command
    w: float  # rad/s command
    trajectory: np.ndarray  # (T + 1, 3) poses x, y, θ in odom: the chosen (or braking) rollout
    reason: str = ""  # why, in words
    critics: dict[str, CriticScore] = field(default_factory=dict)  # the winner's scores
    replan_requested: bool = False
    local_goal: tuple[float, float] | None = None
    xi: float | None = None  # this step's adaptive speed weight (idwa)
    candidates: cr.Candidates | None = None  # every candidate and its per-critic scores, for debugging
    moving: list[tracking.MovingObstacle] = field(default_factory=list)  # tracks predicted this step


class Controller:
    """A DWA-family controller: a set of critics and whether it follows a global path."""

    def __init__(self, name: str, config: ControllerConfig, critics: list[cr.Critic], follows_path: bool,
                 predict_motion: bool = False):
        self.name = name
        self.config = config
        self.critics = critics
        self.follows_path = follows_path
        self.tracker = tracking.Tracker(config.tracking) if predict_motion else None
        self.progress = ProgressMonitor(config.stuck_window_s, config.stuck_progress_m)
        self.recovery = RotateRecovery(config.limits, config.control_period_s,
                                       config.recovery_turn_rad, config.recovery_timeout_s)
        self._last_command: tuple[float, float] | None = None  # (v, ω) of the last output
        self._brake_from: tuple[float, float, float] | None = None  # committed brake: t_b, v_b, k_b
        self._braking = False  # this step gave the committed brake
        self.reset()

    def reset(self) -> None:
        """Forget the path, goal, local goal and stuck state."""
        self._path: GlobalPath | None = None
        self._goals: LocalGoals | None = None
        self._goal: tuple[float, float] | None = None
        self._recoveries = 0
        self._stuck = False
        self.progress.reset()
        self.recovery.active = False
        if self.tracker is not None:
            self.tracker.reset()
        self._last_command = self._brake_from = None

    # -- one step ---------------------------------------------------------------------------

    def step(self, inp: Input) -> Output:
        """One control step. Keeps the command it gives: a no-admissible brake brakes from it."""
        self._braking = False
        out = self._step(inp)
        if not self._braking:
            self._brake_from = None  # anything but the committed brake ends it
        self._last_command = (out.v, out.w)
        return out

    def _step(self, inp: Input) -> Output:
        cfg = self.config
        stale = self._staleness(inp)
        if stale:
            return self._brake(inp, Status.STALE_INPUT, stale)
        goal = self._take_plan(inp)
        if goal is None:
            why = "no global path" if self.follows_path else "no goal"
            return self._brake(inp, Status.NO_PLAN, why)
        xy = (inp.pose[0], inp.pose[1])
        if goal_reached(xy, goal, cfg.goal_tolerance_m):
            self.progress.reset()
            return Output(inp.stamp_s, Status.GOAL_REACHED, 0.0, 0.0, np.array([inp.pose], dtype=float),
                          reason=f"within {cfg.goal_tolerance_m} m of the goal", local_goal=goal)
        if self._goals is not None:
            self._goals.update(xy)
        held = self._stuck_handling(inp, goal)
        if held is not None:
            return held
        return self._plan(inp, goal)

    def _plan(self, inp: Input, goal: tuple[float, float]) -> Output:
        cfg, lim, dt = self.config, self.config.limits, self.config.control_period_s
        v0, w0 = inp.velocity
        target, next_target, reach = self._targets(goal, inp.pose)
        final = next_target is None

        win = window.dynamic_window(v0, w0, lim, dt)
        if final:  # the goal approach rule: a speed from which the goal can be stopped at and turned into
            cap = window.approach_speed(inp.pose, goal, reach, lim, cfg.goal_approach_radius_m)
            win = window.Window(win.v_lo, max(win.v_lo, min(win.v_hi, cap)), win.w_lo, win.w_hi)
        if self.tracker is not None and self.tracker.scans + 1 < cfg.warmup_scans:
            # a fresh tracker (a restart) knows no mover yet: slower until it has seen warmup_scans
            win = window.Window(win.v_lo, max(win.v_lo, min(win.v_hi, cfg.warmup_speed_mps)), win.w_lo, win.w_hi)
        v, w = window.sample(win, cfg.v_samples, cfg.w_samples)
        local = window.rollout(v, w, dt, cfg.steps)

        ret = density.returns_from_scan(inp.scan.ranges, inp.scan.angle_min, inp.scan.angle_increment,
                                        inp.scan.range_min, inp.scan.range_max)
        # Moving obstacles (ours): their returns leave the static field, and a disc per track is
        # predicted at center + v·τ for each rollout time τ instead.
        static, moving = ret.points, []
        if self.tracker is not None:
            seen = self.tracker.update(inp.scan.stamp_s, inp.pose, ret)
            static, moving = ret.points[~seen.moving_mask], seen.moving
        reach_m = cfg.clearance_cap_m + cfg.robot_radius_m
        # exact enough where contact is decided
        refine_m = cfg.robot_radius_m + max(cfg.safety_margin_m, cfg.contact_margin_m) + 3.0 * cfg.grid_resolution_m
        clearance = window.point_clearance(local[..., :2], static, reach_m, cfg.grid_resolution_m,
                                           refine_m) - cfg.robot_radius_m
        # (24) with Dis the free arc less one period's travel (the command holds for Δt before
        # braking could start), and no contact sooner than contact_time_s at the pair's speed: a
        # contact late in the horizon (a wall behind the goal) does not rule a pair out, one within
        # reach of a moving obstacle's next seconds does.
        def admissible(clr):
            free, contact = window.free_length(clr, v, dt, cfg.contact_margin_m, with_index=True,
                                               slack_m=cfg.contact_slack_m, floor_m=cfg.safety_margin_m)
            ok = window.admissible(v, w, free - np.abs(v) * dt, lim) & (free >= np.abs(v) * cfg.contact_time_s)
            if cfg.braking_admissibility:  # the same rule as (24)'s speed bound, stated as a halt before the point
                ok &= safety.can_stop(free, v, dt, lim.max_decel_mps2)
            return ok, contact

        ok, contact = admissible(clearance)
        evade, backoff, passing, relaxed, escaping = None, None, False, False, False
        if moving and cfg.braking_admissibility:
            tau = dt * np.arange(local.shape[1])
            pred = tracking.predicted_clearance(local[..., :2], tau, moving, inp.pose, reach_m,
                                                cfg.prediction_growth_mps) - cfg.robot_radius_m
            clearance = np.minimum(clearance, pred)  # the critics still see where movers will be
            ok_static = ok
            ok, contact = admissible(clearance)
            held = cfg.stop_hypothesis and v0 > cfg.stop_hypothesis_above_mps
            hypotheses = moving + [tracking.stopped(m) for m in moving] if held else moving
            halts, roomy, swept_off = safety.mover_admissible(
                local, v, dt, lim.max_decel_mps2, cfg.stop_wait_s, hypotheses, inp.pose, cfg.robot_radius_m,
                cfg.contact_margin_m, cfg.sweep_ahead_s, cfg.prediction_growth_mps, cfg.uncertainty_k,
                cfg.sweep_buffer_m)
            # Preferred: a buffer beyond the margin, so that the next step's slightly different prediction
            # still leaves the chosen pair's braking path admissible (it is the path the base brakes along)
            ok = ok & roomy if (ok & roomy).any() else ok & halts
            if not ok.any():
                # held on, every pair meets a predicted disc within contact_time_s, but some can still
                # halt outside every swept area: the best of those (the next step may brake)
                ok, relaxed = ok_static & halts, True
            if not ok.any() and v0 <= lim.max_decel_mps2 * dt + 1e-9 and ok_static.any():
                # halted inside a swept area, a mover coming: back off along the safest direction
                # (standing there, paper-dyn-2 seed 3 was run into by a box at 0.4 m/s)
                backoff = np.where(ok_static, swept_off, -np.inf)
        elif moving:
            tau = dt * np.arange(local.shape[1])
            pred = tracking.predicted_clearance(local[..., :2], tau, moving, inp.pose, reach_m,
                                                cfg.prediction_growth_mps) - cfg.robot_radius_m
            clearance = np.minimum(clearance, pred)
            ok_static = ok
            ok, contact = admissible(clearance)
            # (24) against things that move: held one period, then braked to a halt along its arc
            # (and waiting there a while), the candidate must not be run into by a predicted track.
            # Above stop_hypothesis_above_mps each track twice: going on at its velocity, and stopped where
            # it is now. A track may stop or turn back (a patrol's waypoint) when the robot is right behind
            # it, and the constant-velocity disc alone let the robot close in at 1.2 m/s on where it had
            # just been (paper-dyn-6 seed 2). Not when slower: a robot waiting to go behind paper-s2's box
            # was then held there until the timeout.
            held = cfg.stop_hypothesis and v0 > cfg.stop_hypothesis_above_mps
            hypotheses = moving + [tracking.stopped(m) for m in moving] if held else moving
            if cfg.turn_back_hypothesis:
                hypotheses = hypotheses + [tracking.turned_back(m) for m in moving]
            braked_xy, braked_tau = window.braking_path(local, v, dt, lim.max_decel_mps2, cfg.stop_wait_s)
            bc = tracking.predicted_clearance(braked_xy, braked_tau, hypotheses, inp.pose, refine_m,
                                              cfg.prediction_growth_mps)  # only contacts matter here
            bc -= cfg.robot_radius_m
            hit = (bc[:, 1:] <= cfg.contact_margin_m) & (bc[:, 1:] < bc[:, :1] - 1e-9)
            # held on, not braked, the pair keeps pass_margin_m off every predicted track over the whole
            # horizon (turning in place in a track's way does not: no "nearer than now" leniency here)
            rolling = ok & (pred.min(axis=1) > cfg.pass_margin_m)
            ok &= ~hit.any(axis=1)
            if rolling.any() and not ok.any():
                # every braking path ends where a track is going, but some pairs held on keep clear of it:
                # go on through rather than stop in its way (paper-dyn-6 seed 0: braked to a halt in a
                # disc's lane, 0.2 m off its center)
                ok, passing = rolling, True
            elif not ok.any() and (sound := ok_static | self._brakes_clear(braked_xy, static, reach_m, refine_m)).any():
                # every pair whose braking path (or held-on rollout) is free of static obstacles is (or may
                # be) run into when braked. A pair whose way out (held, then accelerated on its arc:
                # window.escape_rollout) meets nothing in the horizon goes on out through, chosen by the
                # critics (paper-dyn-4 seed 0: braking along the lane of a disc halted the robot in it, and
                # the disc ran into it). Else evade, braking: first the pairs whose braking path and wait
                # no predicted disc reaches at all, the one keeping furthest off; else the pair whose
                # braking path or way out is run into last (time to act, for the obstacle too), then the
                # one keeping furthest off. The braking path's own static check (not only the held-on
                # rollout's) lets a brake bend away from a mover's lane toward a static obstacle it
                # halts short of (paper-dyn-2, guided: held on, the arcs off the box's lane met a disc,
                # and only those into the lane were left).
                first = np.where(hit.any(axis=1), np.argmax(hit, axis=1), np.inf)
                least = braked_least = bc.min(axis=1)
                untouched = sound & (braked_least > 0.0) & cfg.evade_escape
                if cfg.evade_escape:
                    out_first, out_least = self._escape_contact(v, w, static, hypotheses, inp.pose, reach_m, refine_m)
                    clean = sound & np.isinf(out_first)
                    if clean.any():
                        ok, escaping = clean, True
                    else:
                        least = np.where(out_first > first, out_least, least)
                        first = np.maximum(first, out_first)
                if not escaping:
                    first = np.minimum(first, hit.shape[1])  # none in the horizon: ties go to clearance
                    evade = np.where(sound, first + np.clip(least, -1.0, 1.0) / 4.0, -np.inf)
                    # untouched pairs rank above every pair that a predicted disc comes within the margin of
                    evade = np.where(untouched, hit.shape[1] + 2.0 + np.minimum(braked_least, 1.0), evade)

        xi = None
        if any(isinstance(c, cr.AdaptiveSpeedCritic) for c in self.critics):
            ds = density.safety_distance(cfg.safety_gamma, lim.max_speed_mps, lim.max_accel_mps2)
            min_obs = density.dense_min_obs(ret, cfg.robot_radius_m, cfg.inflation_m, cfg.dense_gap_factor,
                                            cfg.cluster_join_m, cfg.dense_sector_rad)
            xi = density.adaptive_weight(min_obs, ds, cfg.xi_min, cfg.speed_weight)
        cand = cr.Candidates(v, w, window.to_world(local, inp.pose), clearance.min(axis=1), ok, contact=contact)
        ctx = cr.Context(target=np.asarray(target, dtype=float), reach_radius_m=reach,
                         next_target=None if final else np.asarray(next_target, dtype=float),
                         v_max_mps=lim.max_speed_mps, path=self._path, xi=1.0 if xi is None else xi)

        if backoff is not None:
            best = int(np.argmax(backoff))
            return Output(inp.stamp_s, Status.NO_ADMISSIBLE, float(v[best]), float(w[best]), cand.poses[best],
                          reason=f"halted inside a mover's swept area: backing off along the safest direction "
                                 f"({float(backoff[best]):+.2f} m off it)",
                          local_goal=tuple(map(float, target)), xi=xi, candidates=cand, moving=moving)
        if evade is not None:  # no stop is safe from a moving track: the candidate that keeps furthest off
            best = int(np.argmax(evade))
            return Output(inp.stamp_s, Status.NO_ADMISSIBLE, float(v[best]), float(w[best]), cand.poses[best],
                          reason=f"every braking path of {v.size} candidates is run into by a moving obstacle: "
                                 f"evading, the latest contact ({dt * round(float(evade[best])):.1f} s)",
                          local_goal=tuple(map(float, target)), xi=xi, candidates=cand, moving=moving)
        if not ok.any():  # brake along the current arc: the one found free at the last step
            why = (f"none of {v.size} candidates can halt before the static points and outside the movers' "
                   f"swept areas: braking" if cfg.braking_admissibility and moving else
                   f"none of {v.size} candidates is admissible (contact within {cfg.horizon_s} s or braking limit (24))")
            def braking_clearance(local_poses: np.ndarray) -> np.ndarray:
                """Clearance (N, K + 1) along braking paths (N, K + 1, 3): static points and tracks."""
                c = window.point_clearance(local_poses[..., :2], static, reach_m, cfg.grid_resolution_m, refine_m)
                if moving:
                    tau = dt * np.arange(local_poses.shape[1])
                    c = np.minimum(c, tracking.predicted_clearance(local_poses[..., :2], tau, moving, inp.pose, reach_m,
                                                                   cfg.prediction_growth_mps))
                return c - cfg.robot_radius_m

            out = self._committed_brake(inp, why, braking_clearance)
            out.candidates, out.xi, out.local_goal, out.moving = cand, xi, tuple(map(float, target)), moving
            return out

        total = np.zeros(v.size)
        raws, norms, weights = {}, {}, {}
        for critic in self.critics:
            raw = critic.score(cand, ctx)
            norm = cr.normalise(raw, ok, critic.resolution)
            weights[critic.name] = critic.weight_in(ctx)
            raws[critic.name], norms[critic.name] = raw, norm
            cand.scores[critic.name] = weights[critic.name] * norm
            total += cand.scores[critic.name]
        total[~ok] = np.inf
        cand.total = total
        best = int(np.argmin(total))  # first of equals: deterministic
        scores = {n: CriticScore(float(raws[n][best]), float(norms[n][best]), float(weights[n]),
                                 float(cand.scores[n][best])) for n in raws}
        return Output(inp.stamp_s, Status.OK, float(v[best]), float(w[best]), cand.poses[best],
                      reason=f"best of {int(ok.sum())} admissible / {v.size} candidates"
                             + (": every braking path is run into by a moving obstacle, going on through" if passing else "")
                             + (": every braking path is run into by a moving obstacle, going out on a way that meets nothing"
                                if escaping else "")
                             + (": every held-on pair meets a predicted mover, but this one halts outside its swept area"
                                if relaxed else ""),
                      critics=scores,
                      local_goal=tuple(map(float, target)), xi=xi, candidates=cand, moving=moving)

    # -- helpers ----------------------------------------------------------------------------

    def _escape_contact(self, v, w, static, moving, pose, reach_m: float, refine_m: float):
        """Each candidate's way out (window.escape_rollout: held one period, then accelerated at va on
        its turn rate): the step (N,) of its first contact with a static point or a predicted track
        (+inf: none in the horizon), and its least clearance (N,). A contact is a pose within the
        contact margin and nearer than now, as for the braking paths."""
        cfg, dt = self.config, self.config.control_period_s
        xy = window.escape_rollout(v, w, cfg.limits, dt, cfg.steps)
        tau = dt * np.arange(xy.shape[1])
        c = np.minimum(window.point_clearance(xy, static, reach_m, cfg.grid_resolution_m, refine_m),
                       tracking.predicted_clearance(xy, tau, moving, pose, reach_m, cfg.prediction_growth_mps))
        c -= cfg.robot_radius_m
        hit = (c[:, 1:] <= cfg.contact_margin_m) & (c[:, 1:] < c[:, :1] - 1e-9)
        return np.where(hit.any(axis=1), np.argmax(hit, axis=1).astype(float), np.inf), c.min(axis=1)

    def _brakes_clear(self, braked_xy, static, reach_m: float, refine_m: float) -> np.ndarray:
        """(N,) bool: the candidate's braking path (window.braking_path: held one period, braked at the
        limit along its arc, then standing) keeps more than the safety margin off every static point."""
        cfg = self.config
        c = window.point_clearance(braked_xy, static, reach_m, cfg.grid_resolution_m, refine_m) - cfg.robot_radius_m
        return c.min(axis=1) > cfg.safety_margin_m

    def _staleness(self, inp: Input) -> str:
        limit = self.config.stale_after_s
        for what, stamp in (("scan", inp.scan.stamp_s), ("odometry", inp.odom_stamp_s)):
            if stamp is not None and abs(inp.stamp_s - stamp) > limit:
                return f"{what} stamp {stamp:.3f} s is {inp.stamp_s - stamp:+.3f} s off the step at {inp.stamp_s:.3f} s"
        return ""

    def _take_plan(self, inp: Input) -> tuple[float, float] | None:
        """Adopt a new path or goal; return the final goal or None.

        A new goal starts afresh (progress, recoveries, stuck). A new path for the same goal does
        not: the progress mark moves over to it (`ProgressMonitor.rebase`), a recovery under way runs
        on, and the recovery count and stuck stay. A recovery asks for a replan, so a reset here made
        every recovery end at the next step and its count never pass 1 (chaos run 27)."""
        path = inp.path if inp.path is not None and len(inp.path) >= 2 else None
        if self.follows_path:
            if path is None:
                return None
            if self._path is None or not self._path.same(path):
                xy = inp.pose[:2]
                before = None if self._goals is None else self._goals.remaining_m(xy)
                self._path = GlobalPath(path, self.config.path_resample_m)
                self._goals = LocalGoals(self._path, self.config.local_goal_radius_m, self.config.pass_radius_m,
                                         xy)  # the node after the robot's place on it
                if before is not None:
                    self._goals.update(xy)
                    self.progress.rebase(self._goals.remaining_m(xy) - before)
        goal = inp.goal if inp.goal is not None else (tuple(path[-1]) if path is not None else None)
        if goal is None:
            return None
        goal = (float(goal[0]), float(goal[1]))
        if goal != self._goal:
            self._goal = goal
            self._new_goal()
        return goal

    def _new_goal(self) -> None:
        self.progress.reset()
        self._recoveries = 0
        self._stuck = False
        self.recovery.active = False

    def _targets(self, goal, xy) -> tuple[tuple[float, float], tuple[float, float] | None, float]:
        """The local goal, the key node after it (None when it is the goal) and its reach radius.

        Within goal_approach_radius_m of the final goal the target is the goal itself, whatever key
        node is current: a node just before the goal would otherwise pull the robot past it."""
        cfg = self.config
        near = math.hypot(goal[0] - xy[0], goal[1] - xy[1]) <= cfg.goal_approach_radius_m
        if self._goals is None or self._goals.next_goal is None or near:
            return goal, None, cfg.goal_reach_fraction * cfg.goal_tolerance_m  # aim inside the tolerance
        return tuple(self._goals.goal), tuple(self._goals.next_goal), cfg.local_goal_radius_m

    def _remaining(self, inp: Input, goal) -> float:
        if self._goals is not None:
            return self._goals.remaining_m(inp.pose[:2])
        return math.hypot(goal[0] - inp.pose[0], goal[1] - inp.pose[1])

    def _stuck_handling(self, inp: Input, goal) -> Output | None:
        """Recovering, stuck, or None to plan normally."""
        v0, w0 = inp.velocity
        cfg = self.config
        if self.recovery.active:
            v, w = self.recovery.step(inp.stamp_s, inp.pose[2], v0, w0)
            if not self.recovery.active:
                self.progress.restart(inp.stamp_s)  # a new window, the mark kept
            return self._command(inp, Status.RECOVERING, v, w, f"recovery {self._recoveries} of "
                                 f"{cfg.max_recoveries}: braking, then rotating in place", True,
                                 keep_curvature=True)
        if self._stuck:  # until a new goal: no plan for this one changes what the recoveries found
            return self._brake(inp, Status.STUCK, f"no progress after {self._recoveries} recoveries", False,
                               keep_curvature=True)
        stalled = self.progress.update(inp.stamp_s, self._remaining(inp, goal))
        if self.progress.progressed:  # ground covered past the best so far, never a plan arriving
            self._recoveries = 0
        if stalled:
            if self._recoveries >= cfg.max_recoveries:
                self._stuck = True
                return self._brake(inp, Status.STUCK, f"no progress after {self._recoveries} recoveries", False,
                                   keep_curvature=True)
            self._recoveries += 1
            s = inp.scan
            bearings = s.angle_min + s.angle_increment * np.arange(np.size(s.ranges))
            self.recovery.start(inp.stamp_s, inp.pose[2], free_side(bearings, np.asarray(s.ranges), s.range_max))
            v, w = self.recovery.step(inp.stamp_s, inp.pose[2], v0, w0)
            why = (f"less than {cfg.stuck_progress_m} m of progress in {cfg.stuck_window_s} s: recovery "
                   f"{self._recoveries} of {cfg.max_recoveries}")
            return self._command(inp, Status.RECOVERING, v, w, why, True, keep_curvature=True)
        return None

    def _brake(self, inp: Input, status: Status, reason: str, replan: bool = False,
               keep_curvature: bool = False) -> Output:
        v, w = window.brake_command(inp.velocity[0], inp.velocity[1], self.config.limits,
                                    self.config.control_period_s, keep_curvature)
        return self._command(inp, status, v, w, reason, replan, keep_curvature)

    def _committed_brake(self, inp: Input, reason: str, clearance_of=None) -> Output:
        """Nothing admissible: brake at vb on a profile fixed when braking began, on the freest arc.

        At its first tick the brake latches the last commanded v_b > 0, its curvature k_b = ω_b/v_b and
        the stamp t_b; every tick then commands v = max(0, v_b − vb·(t − t_b + Δt)). Time is the stamps.
        Odometry lags the command by up to a tick, so a brake rebuilt each tick from the measured v
        lost deceleration (0.351 m/s² for 0.4 in chaos run 41), and the measured ω/v, biased low,
        straightened the arc toward an obstacle. The base never decelerates faster than vb, so a
        target on this profile brakes it at the full rate whatever the latency. The measured speed
        less vb·Δt bounds the command too (a base already slower than the profile), which only brakes
        harder. Without a forward command to latch (a fresh controller, reversing) the brake is
        taken from odometry as before.

        The arc (ours, an addition; `brake_steering`): when the committed arc's braking path comes
        within the contact margin (`clearance_of`: static points and tracks), the brake may bend its
        curvature as far as the yaw acceleration allows from the last command (five turn rates over
        ω ± ωa·Δt) and takes the one whose braking path meets the margin latest, then keeps the most
        clearance; the committed curvature wins ties (within 1 mm). A committed arc that halts clear
        is kept: bending off it toward more room turned a robot into a box's lane (paper-dyn-4 seed
        2). The speed profile is the same on every arc. Chaos run 45 braked straight on into a wall
        after a stall under load; a disc 0.35 m off the line ahead is missed by 0.1 m with the bend
        and hit 0.15 m deep without it (test_controller)."""
        lim, dt = self.config.limits, self.config.control_period_s
        if self._brake_from is None or inp.stamp_s < self._brake_from[0]:
            v_b, w_b = self._last_command if self._last_command is not None else inp.velocity
            if v_b <= 0.0:
                return self._brake(inp, Status.NO_ADMISSIBLE, reason, keep_curvature=True)
            self._brake_from = (inp.stamp_s, v_b, w_b / v_b)
        t_b, v_b, k_b = self._brake_from
        v = max(0.0, v_b - lim.max_decel_mps2 * (inp.stamp_s - t_b + dt))
        v = min(v, max(0.0, inp.velocity[0] - lim.max_decel_mps2 * dt))
        if clearance_of is not None and v > 0.0 and self.config.brake_steering:
            k_b = self._freest_curvature(v, k_b, clearance_of)
            self._brake_from = (t_b, v_b, k_b)
        self._braking = True
        return self._command(inp, Status.NO_ADMISSIBLE, v, k_b * v, reason, False, keep_curvature=True)

    def _freest_curvature(self, v: float, k_keep: float, clearance_of) -> float:
        """The committed curvature while its braking path at v halts clear; else, of it and the ones
        the yaw acceleration reaches from the last turn rate this tick, the one whose braking path
        meets the contact margin latest, then keeps the most clearance (ties: committed)."""
        lim, dt = self.config.limits, self.config.control_period_s
        w_prev = self._last_command[1] if self._last_command is not None else k_keep * v
        turns = np.clip(w_prev + lim.max_yaw_accel_rps2 * dt * np.array([-1.0, -0.5, 0.0, 0.5, 1.0]),
                        -lim.max_yaw_rate_rps, lim.max_yaw_rate_rps)
        ks = np.concatenate([[k_keep], turns / v])
        steps = int(math.ceil(v / lim.max_decel_mps2 / dt)) + 1
        paths = np.stack([window.brake_rollout(v, k * v, lim, dt, steps, keep_curvature=True) for k in ks])
        clear = clearance_of(paths)
        # first the path that meets the contact margin latest (more speed shed), then the most clearance
        hit = clear[:, 1:] <= self.config.contact_margin_m
        free_steps = np.where(hit.any(axis=1), np.argmax(hit, axis=1), hit.shape[1])
        least = clear.min(axis=1)
        if free_steps[0] == hit.shape[1]:  # the committed arc halts clear of everything: keep it
            return float(k_keep)
        best = max(range(len(ks)), key=lambda j: (free_steps[j], least[j]))
        if free_steps[0] == free_steps[best] and least[0] >= least[best] - 1e-3:
            return float(k_keep)
        return float(ks[best])

    def _command(self, inp: Input, status: Status, v: float, w: float, reason: str, replan: bool,
                 keep_curvature: bool = False) -> Output:
        cfg = self.config
        local = window.brake_rollout(v, w, cfg.limits, cfg.control_period_s, cfg.steps, keep_curvature)
        return Output(inp.stamp_s, status, v, w, window.to_world(local, inp.pose), reason=reason,
                      replan_requested=replan,
                      local_goal=None if self._goals is None else tuple(map(float, self._goals.goal)))


CONTROLLERS = ("idwa", "dwa")


def make_controller(name: str, config: ControllerConfig | None = None) -> Controller:
    """The controller by name: "dwa" (Sec. 4: straight for the goal, cost (25)) or "idwa"
    (Sec. 5-6: key nodes as local goals, ξ of (29) and Mis of (30)-(32), cost (33))."""
    cfg = config or ControllerConfig()
    heading = cr.HeadingCritic(cfg.heading_weight, resolution=0.3)  # rad
    clearance = cr.ClearanceCritic(cfg.clearance_weight, resolution=cfg.clearance_cap_m, cap_m=cfg.clearance_cap_m)
    if name == "dwa":
        return Controller(name, cfg, [heading, clearance, cr.SpeedCritic(cfg.speed_weight, resolution=0.05)],
                          follows_path=False, predict_motion=bool(cfg.predict_motion))
    if name == "idwa":
        speed_cls = cr.AdaptiveSpeedCritic if cfg.adaptive_speed else cr.SpeedCritic
        critics = [heading, clearance, speed_cls(cfg.speed_weight, resolution=0.05)]
        if cfg.path_offset:
            critics.append(cr.PathOffsetCritic(cfg.path_weight, resolution=0.5))  # m
        return Controller(name, cfg, critics, follows_path=True,
                          predict_motion=cfg.predict_motion is None or cfg.predict_motion)
    raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
