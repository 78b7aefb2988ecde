"""Execution of plans on a simulated base, without ROS: the logic behind the ``sim_base`` node.

A ``PlanExecutor`` holds the base's state (where it is, the route ahead, the repeated cycle of a
lasso, the plan or goal waiting for the next waypoint, the blocked edges, the TaskMonitor of the
formula being executed) and is driven by method calls: ``set_graph`` (a map arrived),
``execute`` (a plan), ``navigate_to`` / ``cancel_navigation`` (a goal waypoint), ``stop``,
``set_edge_blocked`` and ``tick(dt)`` (time passed). Every one of them returns the events it
caused, in order (``Event``, the dataclasses of ``apmdp_planner.core.execution_types``); the
caller publishes what they say. Reads go through properties (``status``, ``position``...).

Motion rule: an edge being walked is always finished. A new plan, a stop, a cancel, a
navigate_to goal or a block of an edge the route uses take effect at the next waypoint, so the
base is always at a waypoint when a plan or goal starts; when the base stands at a waypoint
(it has not left along the next edge yet) they take effect at once. A lasso repeats its cycle
until a new plan, a stop or a navigate_to goal replaces it. On every waypoint reached the
monitor steps (the start of a plan is its first step); a ``violated`` verdict aborts the plan.
When the remaining route uses a blocked edge, the base replans from the waypoint it is at and
the monitor's automaton states (``plan_task(..., automaton_states=...)``) or aborts with the
planner's reason; a navigate_to goal takes the shortest free path again.

The executor is not thread-safe: a caller with several threads serializes the calls.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from lang2ltl2_ltl.errors import FormulaError

from apmdp_planner.core.errors import PlannerError
from apmdp_planner.core.execution_types import (
    Aborted,
    EdgeChanged,
    Event,
    ExecutionStatus,
    LogSink,
    Moved,
    NavigationFeedback,
    NavigationFinished,
    PlanDone,
    Replanned,
    StatusChanged,
    TaskState,
    WaypointReached,
    log_sink,
)
from apmdp_planner.core.graph import WaypointGraph, normalize_blocked, shortest_path
from apmdp_planner.core.monitor import VIOLATED, TaskMonitor
from apmdp_planner.core.planner import PlanResult, plan_task

__all__ = ["MAX_ARRIVALS_PER_TICK", "PlanExecutor"]

#: The most waypoints one tick arrives at; the rest of that tick's walk is dropped.
MAX_ARRIVALS_PER_TICK = 1000


@dataclass(frozen=True)
class _Goal:
    """A navigate_to goal: the caller's id and the waypoint it asks for."""

    goal_id: int
    waypoint: str


class PlanExecutor:
    """The simulated base: executes plans and navigate_to goals and monitors the formula.

    ``speed_mps`` is the walking speed along edges; ``start_waypoint`` where the base starts on
    its first map ("" or a waypoint the map lacks: the map's first waypoint); ``logger`` a
    ``logging.Logger``, an rclpy logger, or a callable taking each message (default: this
    module's ``logging`` logger).
    """

    def __init__(self, speed_mps: float, start_waypoint: str = "",
                 logger: LogSink | Callable[[str], object] | None = None) -> None:
        """Prepare a base without a map (state IDLE, "waiting for a map")."""
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"speed_mps is {speed_mps}; give a positive walking speed")
        self.speed_mps = float(speed_mps)
        self.start_waypoint = start_waypoint
        self._log = log_sink(logger, __name__)
        self._graph: WaypointGraph | None = None
        self._at = ""
        self._position = (0.0, 0.0)
        self._route: list[str] = []
        self._cycle: list[str] = []
        self._travelled = 0.0
        #: The plan waiting for the next waypoint, with its command and sequence number.
        self._pending: tuple[PlanResult, str, int] | None = None
        self._pending_navigation: _Goal | None = None
        self._navigation: _Goal | None = None
        self._monitor: TaskMonitor | None = None
        self._blocked: set[frozenset[str]] = set()
        self._state = TaskState.IDLE
        self._ltl = ""
        #: The command (and its /nl_command sequence number) of the plan being executed.
        self._command, self._sequence = "", 0
        self._visited: list[str] = []
        self._progress = ""
        self._automaton_state = -1
        self._message = "waiting for a map"
        self._events: list[Event] = []
        #: How many times a blocked edge made the base look for another route.
        self.replan_count = 0

    # --- reads -------------------------------------------------------------------------------

    @property
    def graph(self) -> WaypointGraph | None:
        """The waypoint graph of the last map (None before the first)."""
        return self._graph

    @property
    def current_waypoint(self) -> str:
        """The waypoint the base is at, or last left ("" before a map)."""
        return self._at

    @property
    def position(self) -> tuple[float, float]:
        """The base's (x, y) in the map frame, metres, as of the last call."""
        return self._position

    @property
    def route(self) -> tuple[str, ...]:
        """The waypoints still ahead in this pass, the one being walked to first."""
        return tuple(self._route)

    @property
    def cycle(self) -> tuple[str, ...]:
        """The lasso's cycle, walked again each time the route runs out (empty otherwise)."""
        return tuple(self._cycle)

    @property
    def visited(self) -> tuple[str, ...]:
        """The waypoints reached in the current plan or goal, its start first."""
        return tuple(self._visited)

    @property
    def moving(self) -> bool:
        """Whether the base is between two waypoints (it then finishes that edge first)."""
        return bool(self._route) and self._travelled > 0

    @property
    def status(self) -> ExecutionStatus:
        """The current status (what ``StatusChanged`` events carry)."""
        return ExecutionStatus(self._state, self._ltl, self._at, tuple(self._visited),
                               self._automaton_state, self._progress, self._message,
                               self._command, self._sequence)

    # --- commands ----------------------------------------------------------------------------

    def set_graph(self, graph: WaypointGraph, name: str = "") -> list[Event]:
        """Take a new map (``name`` only for messages); returns the events it caused.

        When the base's waypoint is in the new map it stays there and its route goes on;
        otherwise it starts over, idle, at ``start_waypoint`` (or the map's first waypoint).
        """
        self._graph = graph
        if self._at not in graph.index:
            start = self.start_waypoint
            if start not in graph.index:
                if start:
                    self._log.error(f"start_waypoint {start!r} is not in map {name!r}; "
                                    "starting at its first waypoint")
                start = graph.ids[0] if graph.ids else ""
            self._reset_motion("the map changed and the base's waypoint is not in it")
            self._at = start
            self._update_position()
            self._set_status(TaskState.IDLE, f"at {start!r}, waiting for a plan")
        return self._take_events()

    def execute(self, plan: PlanResult, command: str = "", sequence: int = 0) -> list[Event]:
        """Execute ``plan`` (it replaces any plan or goal); returns the events it caused.

        ``command`` and ``sequence`` name the command the plan answers; the status reports
        them while the plan runs. An infeasible plan never moves the base: ABORTED with its
        reason. A plan made for another start is planned again from the base's waypoint; a
        plan that names unknown waypoints or jumps between waypoints no edge joins is refused.
        """
        self._finish_navigation(False, "preempted by a new plan")
        if not plan.feasible:
            self._stop_after_edge()
            self._monitor = None
            self._ltl = plan.ltl
            self._command, self._sequence = command, sequence
            self._abort(f"plan refused, not moving: {plan.reason}", progress="")
        elif self._graph is None:
            self._abort("no semantic map received yet; cannot execute the plan")
        elif self.moving:
            self._stop_after_edge()
            self._pending = (plan, command, sequence)
        else:
            self._stop_after_edge()
            self._start_plan(plan, command, sequence)
        return self._take_events()

    def navigate_to(self, waypoint: str, goal_id: int) -> list[Event]:
        """Walk the shortest free path to ``waypoint`` (goal ``goal_id``, the caller's id).

        A goal the map cannot serve finishes at once (``NavigationFinished``, not a success)
        and changes nothing else; an accepted goal replaces any plan or earlier goal.
        """
        goal = _Goal(goal_id, waypoint)
        if self._graph is None or waypoint not in self._graph.index:
            known = "no map received yet" if self._graph is None else "not in the map"
            self._events.append(NavigationFinished(goal_id, False,
                                                   f"waypoint {waypoint!r}: {known}"))
            return self._take_events()
        self._finish_navigation(False, "preempted by a new navigate_to goal")
        self._pending = None
        if self.moving:
            self._stop_after_edge()
            self._pending_navigation = goal
        else:
            self._stop_after_edge()
            self._start_navigation(goal)
        return self._take_events()

    def cancel_navigation(self, goal_id: int) -> list[Event]:
        """Cancel goal ``goal_id`` (the base stops at the next waypoint); unknown ids: no-op."""
        if self._navigation is not None and self._navigation.goal_id == goal_id:
            self._stop_after_edge()
            self._finish_navigation(False, "canceled")
            self._set_status(TaskState.IDLE, "navigate_to canceled")
        elif (self._pending_navigation is not None
              and self._pending_navigation.goal_id == goal_id):
            self._finish_navigation(False, "canceled")
            self._set_status(TaskState.IDLE, "navigate_to canceled")
        return self._take_events()

    def stop(self) -> list[Event]:
        """Stop at the next waypoint and forget the plan or goal (IDLE); returns the events."""
        self._pending = None
        self._finish_navigation(False, "stopped by /stop")
        self._stop_after_edge()
        self._monitor = None  # the task is over: arriving at the edge's end reports nothing
        self._set_status(TaskState.IDLE, "stopped on request")
        return self._take_events()

    def set_edge_blocked(self, a: str, b: str, blocked: bool) -> list[Event]:
        """Block (or free) the edge a-b; returns the events, ``EdgeChanged`` first.

        Raises PlannerError when there is no map yet or no edge joins a and b. When the route
        ahead uses a newly blocked edge, the base replans at the next waypoint (at once when
        it stands at one).
        """
        if self._graph is None:
            raise PlannerError("no semantic map received yet")
        try:
            self._graph.edge_length(a, b)
        except (PlannerError, FormulaError) as error:
            raise PlannerError(f"{error}; name an edge of the map") from error
        pair = frozenset((a, b))
        if blocked:
            self._blocked.add(pair)
        else:
            self._blocked.discard(pair)
        self._events.append(EdgeChanged(a, b, blocked, pair in self._route_edges()))
        if blocked and not self.moving and pair in self._route_edges():
            self._replan(pair)
        return self._take_events()

    def tick(self, dt: float) -> list[Event]:
        """Advance the base by ``dt`` seconds at ``speed_mps``; returns the events, in order.

        A ``dt`` of 0 or less moves nothing; a long ``dt`` walks as many edges as it covers
        (reaching each waypoint in turn, lassos wrapping round), at most
        ``MAX_ARRIVALS_PER_TICK`` of them. Raises ValueError on a non-finite ``dt``.
        """
        if not math.isfinite(dt):
            raise ValueError(f"tick dt is {dt}; give the seconds that passed (finite)")
        budget = self.speed_mps * max(dt, 0.0)
        arrivals = 0
        while self._route and budget > 0 and self._graph is not None:
            following = self._route[0]
            left = self._graph.edge_length(self._at, following) - self._travelled
            if budget >= left:
                budget -= left
                self._arrive(following)
                arrivals += 1
                if arrivals >= MAX_ARRIVALS_PER_TICK:
                    break  # (near) zero-length edges: a lasso of them would spin for ever
            else:
                self._travelled += budget
                budget = 0.0
        self._update_position()
        return self._take_events()

    # --- motion ------------------------------------------------------------------------------

    def _arrive(self, waypoint: str) -> None:
        self._route.pop(0)
        self._at, self._travelled = waypoint, 0.0
        self._visited.append(waypoint)
        self._events.append(WaypointReached(waypoint))
        if self._navigation is not None:
            remaining = self._path_length([waypoint] + self._route)
            self._events.append(NavigationFeedback(self._navigation.goal_id, waypoint,
                                                   remaining))
        if self._pending is not None:
            pending, self._pending = self._pending, None
            self._start_plan(*pending)
            return
        if self._pending_navigation is not None:
            navigation, self._pending_navigation = self._pending_navigation, None
            self._start_navigation(navigation)
            return
        if self._monitor is not None:
            verdict = self._monitor.step(waypoint)
            self._progress, self._automaton_state = verdict.progress, verdict.automaton_state
            if verdict.progress == VIOLATED:
                self._route, self._cycle = [], []
                self._monitor = None
                self._abort(f"the task was violated at {waypoint!r}")
                return
        if not self._route and self._cycle:
            self._route = list(self._cycle)
        blocked_pair = self._first_blocked_on_route()
        if blocked_pair is not None:
            self._replan(blocked_pair)
            return
        if not self._route:
            if self._navigation is not None:
                self._finish_navigation(True, f"reached {waypoint!r}")
                self._set_status(TaskState.DONE, f"reached {waypoint!r}")
            elif self._monitor is not None:
                self._finish_plan(f"plan finished at {waypoint!r}")
            return
        self._set_status(TaskState.RUNNING, f"at {waypoint!r}, next {self._route[0]!r}")

    def _start_plan(self, result: PlanResult, command: str = "", sequence: int = 0) -> None:
        """Start ``result`` from the base's waypoint (the base stands there, the route empty)."""
        graph = self._graph
        assert graph is not None
        self._finish_navigation(False, "preempted by a new plan")
        formula = result.ltl  # as the plan says it (status reports it so)
        self._command, self._sequence = command, sequence
        if not result.waypoints or result.waypoints[0] != self._at:
            # The plan was made for another start (the pose was stale): plan again from here.
            result = plan_task(result.ltl, graph, self._at, self._blocked)
            if not result.feasible:
                self._abort(f"cannot start the plan from {self._at!r}: {result.reason}")
                return
        missing = [w for w in result.waypoints + result.cycle if w not in graph.index]
        if missing:
            self._abort(f"the plan names waypoints not in the map: {missing}")
            return
        walk = list(result.waypoints) + list(result.cycle)
        if result.cycle:
            walk.append(result.cycle[0])
        for a, b in zip(walk, walk[1:], strict=False):
            try:
                graph.edge_length(a, b)
            except (PlannerError, FormulaError):
                self._abort(f"the plan jumps from {a!r} to {b!r}, which no edge of the map "
                            "joins")
                return
        self._ltl = formula
        try:
            self._monitor = TaskMonitor(result.ltl, graph.labels)
        except (PlannerError, FormulaError) as error:
            self._abort(f"cannot monitor {result.ltl!r}: {error}")
            return
        self._route = list(result.waypoints[1:])
        self._cycle = list(result.cycle)
        # The start is the first position of the trace: the monitor reads it first.
        self._visited = [self._at]
        verdict = self._monitor.step(self._at)
        self._progress, self._automaton_state = verdict.progress, verdict.automaton_state
        if not self._route and self._cycle:
            self._route = list(self._cycle)
        blocked_pair = self._first_blocked_on_route()
        if blocked_pair is not None:
            self._replan(blocked_pair)
        elif self._route:
            self._set_status(TaskState.RUNNING, f"executing {len(result.waypoints)} waypoints"
                             + (f" then cycle of {len(result.cycle)}" if result.cycle else ""))
        else:
            self._finish_plan(f"plan finished at {self._at!r}")

    def _start_navigation(self, navigation: _Goal) -> None:
        """Start a goal from the base's waypoint (the base stands there)."""
        graph = self._graph
        assert graph is not None
        self._monitor, self._ltl, self._cycle = None, "", []
        self._command, self._sequence = "", 0
        self._progress, self._automaton_state = "", -1
        try:
            path = shortest_path(graph, self._at, navigation.waypoint, self._blocked)
        except (PlannerError, FormulaError) as error:
            self._route = []
            self._events.append(NavigationFinished(navigation.goal_id, False, str(error)))
            self._abort(str(error))
            return
        self._navigation = navigation
        self._visited = [self._at]
        self._route = path[1:]
        if not self._route:
            self._finish_navigation(True, f"already at {navigation.waypoint!r}")
            self._set_status(TaskState.DONE, f"reached {navigation.waypoint!r}")
        else:
            self._set_status(TaskState.RUNNING, f"navigating to {navigation.waypoint!r}")

    def _replan(self, pair: frozenset[str]) -> None:
        """Find a route around blocked ``pair`` from the base's waypoint, or abort."""
        graph = self._graph
        assert graph is not None
        edge_ends = sorted(pair)
        edge = "-".join(edge_ends)
        self.replan_count += 1
        if self._navigation is not None:
            navigation, self._navigation = self._navigation, None
            self._start_navigation(navigation)
            if self._navigation is not None:
                walk = [self._at] + self._route
                self._events.append(Replanned((edge_ends[0], edge_ends[1]), tuple(walk), (),
                                              self._path_length(walk)))
            return
        if self._monitor is None:
            self._route, self._cycle = [], []
            return
        result = plan_task(self._ltl, graph, self._at, normalize_blocked(self._blocked),
                           automaton_states=self._monitor.states)
        if not result.feasible:
            self._route, self._cycle = [], []
            self._abort(f"edge {edge} is blocked and no other route works from {self._at!r}: "
                        f"{result.reason}")
            return
        self._route = list(result.waypoints[1:])
        self._cycle = list(result.cycle)
        if not self._route and self._cycle:
            self._route = list(self._cycle)
        self._log.info(f"edge {edge} is blocked: replanned from {self._at!r} "
                       f"(cost {result.cost:.1f} m)")
        self._events.append(Replanned((edge_ends[0], edge_ends[1]), result.waypoints,
                                      result.cycle, result.cost))
        if self._route:
            self._set_status(TaskState.RUNNING, f"edge {edge} is blocked: replanned from "
                                                f"{self._at!r} (cost {result.cost:.1f} m)")
        else:
            self._finish_plan(f"edge {edge} is blocked: the task is already satisfied at "
                              f"{self._at!r}")

    # --- helpers -----------------------------------------------------------------------------

    def _take_events(self) -> list[Event]:
        events, self._events = self._events, []
        return events

    def _stop_after_edge(self) -> None:
        """Keep only the edge being walked (if any); forget the rest of the route."""
        self._route = self._route[:1] if self._travelled > 0 else []
        self._cycle = []
        self._pending = None
        if self._pending_navigation is not None:
            goal, self._pending_navigation = self._pending_navigation, None
            self._events.append(NavigationFinished(goal.goal_id, False, "preempted"))

    def _reset_motion(self, reason: str) -> None:
        self._finish_navigation(False, reason)
        self._route, self._cycle, self._travelled = [], [], 0.0
        self._pending = None
        self._monitor = None

    def _finish_navigation(self, success: bool, text: str) -> None:
        for navigation in (self._navigation, self._pending_navigation):
            if navigation is not None:
                self._events.append(NavigationFinished(navigation.goal_id, success, text))
        self._navigation = self._pending_navigation = None

    def _finish_plan(self, message: str) -> None:
        self._set_status(TaskState.DONE, message)
        self._events.append(PlanDone(self._at, self._ltl, self._progress))

    def _abort(self, reason: str, progress: str | None = None) -> None:
        self._log.warning(reason)
        self._set_status(TaskState.ABORTED, reason, progress)
        self._events.append(Aborted(reason))

    def _route_edges(self) -> list[frozenset[str]]:
        walk = [self._at] + self._route
        edges = [frozenset(pair) for pair in zip(walk, walk[1:], strict=False)]
        if self._cycle:
            loop = [self._cycle[-1]] + self._cycle
            edges += [frozenset(pair) for pair in zip(loop, loop[1:], strict=False)]
        return edges

    def _first_blocked_on_route(self) -> frozenset[str] | None:
        for pair in self._route_edges():
            if pair in self._blocked:
                return pair
        return None

    def _path_length(self, walk: list[str]) -> float:
        if self._graph is None:
            return 0.0
        return float(sum(self._graph.edge_length(a, b)
                         for a, b in zip(walk, walk[1:], strict=False)))

    def _update_position(self) -> None:
        graph = self._graph
        if graph is None or not self._at:
            return
        here = graph.positions[self._at]
        position = here
        if self._route and self._travelled > 0:
            there = graph.positions[self._route[0]]
            length = graph.edge_length(self._at, self._route[0]) or 1.0
            share = min(1.0, self._travelled / length)
            position = (here[0] + share * (there[0] - here[0]),
                        here[1] + share * (there[1] - here[1]))
        if position != self._position:
            self._position = position
            self._events.append(Moved(*position))

    def _set_status(self, state: TaskState, message: str, progress: str | None = None) -> None:
        self._state, self._message = state, message
        if progress is not None:
            self._progress = progress
        self._events.append(StatusChanged(self.status))
