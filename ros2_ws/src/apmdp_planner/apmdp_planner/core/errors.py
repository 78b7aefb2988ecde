"""Errors of the planner core. Each message names the input and what to change."""

from __future__ import annotations

__all__ = ["FormulaError", "PlannerError"]


class PlannerError(Exception):
    """Base class of every error raised by apmdp_planner.core."""


class FormulaError(PlannerError, ValueError):
    """An LTL formula that cannot be parsed or is outside what the planner accepts."""
