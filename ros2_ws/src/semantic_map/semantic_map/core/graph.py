"""Graph helpers on a SemanticMap's waypoint graph (connectivity, components), ROS-free."""

from __future__ import annotations

from collections.abc import Iterable

from semantic_map.core.model import SemanticMap

__all__ = ["adjacency", "connected_components", "is_connected"]


def adjacency(semantic_map: SemanticMap, removed: Iterable[str] = ()) -> dict[str, set[str]]:
    """Return each waypoint's neighbours (edges both ways), leaving out ``removed`` waypoints."""
    skip = set(removed)
    neighbours: dict[str, set[str]] = {w: set() for w in semantic_map.waypoints if w not in skip}
    for edge in semantic_map.edges:
        if edge.a in neighbours and edge.b in neighbours:
            neighbours[edge.a].add(edge.b)
            neighbours[edge.b].add(edge.a)
    return neighbours


def connected_components(semantic_map: SemanticMap, removed: Iterable[str] = ()
                         ) -> list[set[str]]:
    """Return the connected components of the waypoint graph, largest first."""
    neighbours = adjacency(semantic_map, removed)
    seen: set[str] = set()
    components: list[set[str]] = []
    for start in neighbours:
        if start in seen:
            continue
        component = {start}
        stack = [start]
        while stack:
            for other in neighbours[stack.pop()]:
                if other not in component:
                    component.add(other)
                    stack.append(other)
        seen |= component
        components.append(component)
    components.sort(key=len, reverse=True)
    return components


def is_connected(semantic_map: SemanticMap, removed: Iterable[str] = ()) -> bool:
    """Return whether every waypoint (except ``removed``) is reachable from every other."""
    return len(connected_components(semantic_map, removed)) <= 1
