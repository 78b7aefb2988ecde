"""What the plan executor speaks: its status, the events its calls return, the log it writes.

``PlanExecutor`` (``apmdp_planner.core.executor``) returns a list of ``Event`` from every call;
each event is a frozen dataclass saying one thing that happened, in order. ``StatusChanged``
carries an ``ExecutionStatus`` (what ``/task_status`` reports); ``Moved`` the new position;
``WaypointReached`` each waypoint arrived at; ``PlanDone`` and ``Aborted`` the end of a plan or
goal; ``Replanned`` a new route around a blocked edge; ``EdgeChanged`` a block or unblock;
``NavigationFeedback`` and ``NavigationFinished`` the progress and result of a navigate_to goal.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, TypeAlias, runtime_checkable

__all__ = [
    "Aborted",
    "EdgeChanged",
    "Event",
    "ExecutionStatus",
    "LogSink",
    "Moved",
    "NavigationFeedback",
    "NavigationFinished",
    "PlanDone",
    "Replanned",
    "StatusChanged",
    "TaskState",
    "WaypointReached",
    "log_sink",
]


class TaskState(enum.IntEnum):
    """What the base is doing (the values of ``lang2ltl2_msgs/TaskStatus``'s constants)."""

    IDLE = 0
    RUNNING = 1
    DONE = 2
    ABORTED = 3


@dataclass(frozen=True)
class ExecutionStatus:
    """A snapshot of the base's progress, as ``/task_status`` reports it.

    ``visited`` are the waypoints reached in the current plan or goal, its start first;
    ``automaton_state`` and ``progress`` are the monitor's last verdict (-1 and "" without one);
    ``command`` and ``sequence`` name the command whose plan this is ("" and 0 when the plan
    came without one, or for a navigate_to goal).
    """

    state: TaskState
    ltl: str
    current_waypoint: str
    visited: tuple[str, ...]
    automaton_state: int
    progress: str
    message: str
    command: str = ""
    sequence: int = 0


@dataclass(frozen=True)
class Moved:
    """The base's position changed (map frame, metres); emitted at most once per tick."""

    x: float
    y: float


@dataclass(frozen=True)
class WaypointReached:
    """The base arrived at ``waypoint`` (before the plan reacts to it)."""

    waypoint: str


@dataclass(frozen=True)
class StatusChanged:
    """The status was set (state or message); the caller publishes it."""

    status: ExecutionStatus


@dataclass(frozen=True)
class PlanDone:
    """The plan's route ended at ``waypoint``; ``progress`` is the monitor's verdict there."""

    waypoint: str
    ltl: str
    progress: str


@dataclass(frozen=True)
class Aborted:
    """The plan or goal was refused or given up; ``reason`` says why (also in the status)."""

    reason: str


@dataclass(frozen=True)
class Replanned:
    """The route used blocked ``edge``; the base follows a new one from ``waypoints[0]``."""

    edge: tuple[str, str]
    waypoints: tuple[str, ...]
    cycle: tuple[str, ...]
    cost: float


@dataclass(frozen=True)
class EdgeChanged:
    """``set_edge_blocked`` changed an edge; ``route_uses`` whether the route ahead used it."""

    a: str
    b: str
    blocked: bool
    route_uses: bool


@dataclass(frozen=True)
class NavigationFeedback:
    """Navigation goal ``goal_id`` reached ``waypoint``; ``distance_remaining`` in metres."""

    goal_id: int
    waypoint: str
    distance_remaining: float


@dataclass(frozen=True)
class NavigationFinished:
    """Navigation goal ``goal_id`` ended: reached (``success``) or not, and why."""

    goal_id: int
    success: bool
    message: str


#: Everything a call can report, in the order it happened.
Event: TypeAlias = (Moved | WaypointReached | StatusChanged | PlanDone | Aborted | Replanned
                    | EdgeChanged | NavigationFeedback | NavigationFinished)


@runtime_checkable
class LogSink(Protocol):
    """A logger with levels: ``logging.Logger`` and rclpy's node logger both fit."""

    def info(self, message: str, /) -> object:
        """Log an informational message."""

    def warning(self, message: str, /) -> object:
        """Log a warning."""

    def error(self, message: str, /) -> object:
        """Log an error."""


class _CallableLog:
    """A LogSink over a plain callable that takes every message, whatever its level."""

    def __init__(self, write: Callable[[str], object]) -> None:
        self._write = write

    def info(self, message: str, /) -> object:
        return self._write(message)

    def warning(self, message: str, /) -> object:
        return self._write(message)

    def error(self, message: str, /) -> object:
        return self._write(message)


def log_sink(logger: LogSink | Callable[[str], object] | None, name: str) -> LogSink:
    """Return ``logger`` as a LogSink.

    A logger with levels is returned as it is, a plain callable is wrapped (it gets every
    message), and None gives the ``logging`` logger called ``name``.
    """
    if logger is None:
        return logging.getLogger(name)
    if isinstance(logger, LogSink):
        return logger
    return _CallableLog(logger)
