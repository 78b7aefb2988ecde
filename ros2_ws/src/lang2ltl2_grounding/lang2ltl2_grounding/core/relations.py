"""The 19 spatial relations of Lang2LTL-2: their phrasings and their geometry.

Frame: the map frame, metres, x east, y north; angles counter-clockwise (CCW) from +x.

Vectors (DESIGN.md section 5)::

    G = ground landmark, R = robot, F = figure landmark
    ground vector  g = R - G      (from the ground landmark to the robot)
    figure vector  f = F - G      (from the ground landmark to the figure)
    theta          = angle from g to f, CCW, in [0, 360)

Viewpoint relations (180 degree wedges, relative to where the robot stands). Picture the
robot R due south of the ground G, looking north at it; g then points south::

                 behind (north half); opposite to = its 90 degree core
                                   |
      left of (west half)  W ----- G ----- E  right of (east half)
                                   |
                 in front of (south half, the robot's side)
                                   |
                                   R   (g points from G down to R)

- ``right of``: f lies in the half circle from g to 180 degrees CCW of g, i.e. theta in
  (0, 180): the cross product g x f > 0. Looking from R at G, that is the right-hand side.
- ``left of``: the other half circle, theta in (180, 360): g x f < 0.
- ``in front of``: the half circle centred on g, on the robot's side of the ground
  (theta within 90 degrees of 0): g . f > 0.
- ``behind``: the half circle centred on -g, the far side of the ground from the robot:
  g . f < 0.
- ``opposite to`` ("across from"): the ground lies between the robot and the figure, the
  quarter circle centred on -g (theta within 45 degrees of 180). A narrower "behind", because
  "across from X" names the place you see straight past X.

Points exactly on a wedge border (f parallel to g for left/right, perpendicular for front/
behind) satisfy neither side; a figure at the ground's position, or a robot standing on the
ground landmark (g = 0, no viewpoint), satisfies no directional relation.

Cardinal relations are absolute, independent of the robot: ``north of`` = f within 90 degrees
of north (f.y > 0, a 180 degree wedge), likewise ``south of`` (f.y < 0), ``east of``
(f.x > 0), ``west of`` (f.x < 0). Diagonals are 90 degree wedges centred on their direction:
``northeast of`` = f.x > 0 and f.y > 0, ``northwest of`` = f.x < 0 and f.y > 0,
``southeast of`` = f.x > 0 and f.y < 0, ``southwest of`` = f.x < 0 and f.y < 0.

The near family (``near``, ``next to``, ``adjacent to``, ``close to``, ``by``) is a distance
test only: |f| <= ``max_distance_m``. That same test applies to every relation with one
ground: a figure farther than ``max_distance_m`` from its ground (50 m outdoors, 2 m indoors)
satisfies nothing.

``at`` is not one of the paper's 19 (it is in :data:`EXTRA_RELATIONS`): "the car at the
bank", a figure at a place. Near-like with a smaller distance: |f| <= ``AT_DISTANCE_FRACTION``
x ``max_distance_m`` (20 m outdoors, 0.8 m indoors).

``between`` (two grounds G1, G2): the strip between the two lines through G1 and G2
perpendicular to the segment G1G2, i.e. the projection of F on the segment falls strictly
inside it (0 < t < 1), and F is at most ``max_distance_m`` from the segment.

Unknown relation phrases are mapped to the most similar known relation by embedding
similarity (:class:`RelationResolver`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from lang2ltl2_grounding.core.errors import SpatialRelationError

if TYPE_CHECKING:
    from lang2ltl2_grounding.core.embeddings import TextEmbedder

__all__ = [
    "AT_DISTANCE_FRACTION",
    "CARDINAL_RELATIONS",
    "EXTRA_RELATIONS",
    "DEFAULT_MAX_DISTANCE_M",
    "NEAR_RELATIONS",
    "RELATIONS",
    "RELATION_PHRASES",
    "VIEWPOINT_RELATIONS",
    "RelationResolver",
    "ground_count",
    "lookup_relation",
    "satisfies",
]

#: Figure-to-ground distance limit outdoors (DESIGN.md: 50 m outdoors, 2 m indoors).
DEFAULT_MAX_DISTANCE_M = 50.0

VIEWPOINT_RELATIONS: tuple[str, ...] = (
    "left of", "right of", "in front of", "behind", "opposite to"
)
NEAR_RELATIONS: tuple[str, ...] = ("near", "next to", "adjacent to", "close to", "by")
CARDINAL_RELATIONS: tuple[str, ...] = (
    "north of",
    "south of",
    "east of",
    "west of",
    "northeast of",
    "northwest of",
    "southeast of",
    "southwest of",
)
#: The 19 relations of the paper and its reference code, canonical spelling.
RELATIONS: tuple[str, ...] = (
    *VIEWPOINT_RELATIONS, *NEAR_RELATIONS, "between", *CARDINAL_RELATIONS
)
#: Relations beyond the paper's 19 (geometry in the module docstring): "at".
EXTRA_RELATIONS: tuple[str, ...] = ("at",)
#: ``at`` holds within this fraction of ``max_distance_m`` (a smaller "near").
AT_DISTANCE_FRACTION = 0.4

# Unit direction of each cardinal relation and the half-angle of its wedge (degrees).
_CARDINAL_WEDGES: dict[str, tuple[tuple[float, float], float]] = {
    "north of": ((0.0, 1.0), 90.0),
    "south of": ((0.0, -1.0), 90.0),
    "east of": ((1.0, 0.0), 90.0),
    "west of": ((-1.0, 0.0), 90.0),
    "northeast of": ((math.sqrt(0.5), math.sqrt(0.5)), 45.0),
    "northwest of": ((-math.sqrt(0.5), math.sqrt(0.5)), 45.0),
    "southeast of": ((math.sqrt(0.5), -math.sqrt(0.5)), 45.0),
    "southwest of": ((-math.sqrt(0.5), -math.sqrt(0.5)), 45.0),
}

_EPSILON = 1e-9
_DIRECTION_WORDS = frozenset({
    "left", "right", "front", "behind", "back", "rear", "north", "south", "east", "west",
    "northeast", "northwest", "southeast", "southwest", "near", "next", "beside", "between",
    "opposite", "across", "adjacent", "close",
})
_KEYWORD_BONUS = 0.2


def _build_phrases() -> dict[str, str]:
    """Return every phrasing of every relation (lower case, single spaces) -> canonical name."""
    phrases: dict[str, str] = {}
    for side in ("left", "right"):
        canonical = f"{side} of"
        for template in (
            "{s} of",
            "to the {s} of",
            "on the {s} of",
            "at the {s} of",
            "to the {s} side of",
            "on the {s} side of",
            "at the {s} side of",
            "on the {s} hand side of",
            "to the {s} hand side of",
            "on the {s}-hand side of",
            "to the {s}-hand side of",
            "{s} side of",
            "{s} hand side of",
            "{s}-hand side of",
            "{s} from",
            "to the {s} from",
        ):
            phrases[template.format(s=side)] = canonical
    for phrase in ("in front of", "at the front of", "in the front of", "ahead of",
                   "out front of"):
        phrases[phrase] = "in front of"
    for phrase in (
        "behind",
        "in back of",
        "at the back of",
        "to the back of",
        "round the back of",
        "around the back of",
        "at the rear of",
        "to the rear of",
        "in the rear of",
    ):
        phrases[phrase] = "behind"
    for phrase in (
        "opposite to",
        "opposite of",
        "opposite",
        "opposite from",
        "across from",
        "across the street from",
        "across the road from",
        "on the opposite side of",
        "on the other side of",
        "facing",
    ):
        phrases[phrase] = "opposite to"
    for phrase in (
        "near",
        "near to",
        "nearby",
        "nearby to",
        "in the vicinity of",
        "in the neighborhood of",
        "not far from",
        "in the area of",
    ):
        phrases[phrase] = "near"
    for phrase in ("next to", "beside", "besides", "alongside", "right next to", "right beside"):
        phrases[phrase] = "next to"
    for phrase in ("adjacent to", "adjoining", "bordering"):
        phrases[phrase] = "adjacent to"
    for phrase in ("close to", "closest to", "nearest to", "close by", "very close to"):
        phrases[phrase] = "close to"
    for phrase in ("by", "right by", "just by", "down by"):
        phrases[phrase] = "by"
    for phrase in ("between", "in between", "halfway between", "midway between"):
        phrases[phrase] = "between"
    for direction in ("north", "south", "east", "west"):
        for spelling in (direction,):
            _add_cardinal(phrases, spelling, f"{direction} of")
    for first in ("north", "south"):
        for second in ("east", "west"):
            canonical = f"{first}{second} of"
            for spelling in (f"{first}{second}", f"{first} {second}", f"{first}-{second}"):
                _add_cardinal(phrases, spelling, canonical)
    return phrases


def _add_cardinal(phrases: dict[str, str], spelling: str, canonical: str) -> None:
    """Add the usual phrasings of a cardinal direction ("to the north of", ...)."""
    adjective = {
        "north": "northern",
        "south": "southern",
        "east": "eastern",
        "west": "western",
    }.get(spelling)
    for template in (
        "{d} of",
        "to the {d} of",
        "on the {d} of",
        "on the {d} side of",
        "at the {d} side of",
        "{d} side of",
        "{d} from",
        "due {d} of",
        "directly {d} of",
        "just {d} of",
    ):
        phrases[template.format(d=spelling)] = canonical
    if adjective:
        phrases[f"on the {adjective} side of"] = canonical
        phrases[f"{adjective} side of"] = canonical


#: Every phrasing the recognizer and the resolver know -> canonical relation name.
RELATION_PHRASES: dict[str, str] = _build_phrases()
for _name in (*RELATIONS, *EXTRA_RELATIONS):
    RELATION_PHRASES.setdefault(_name, _name)


def _normalize_phrase(phrase: str) -> str:
    """Lower-case a relation phrase and squeeze its spaces."""
    return re.sub(r"\s+", " ", phrase.strip().lower())


def lookup_relation(phrase: str) -> str | None:
    """Return the canonical relation for a known phrasing ("across from" -> "opposite to")."""
    return RELATION_PHRASES.get(_normalize_phrase(phrase))


def ground_count(relation: str) -> int:
    """Return how many ground landmarks a canonical relation takes (2 for "between")."""
    return 2 if relation == "between" else 1


class RelationResolver:
    """Map any relation phrase to one of the 19 known relations.

    Known phrasings are looked up in :data:`RELATION_PHRASES`; anything else goes to the
    relation whose phrasings are most similar by embedding cosine similarity, plus 0.2 when a
    phrasing shares a direction word with the phrase ("on the right flank of" -> "right of",
    "at the western edge of" -> "west of"). Without an embedder, unknown phrases raise
    SpatialRelationError.
    """

    def __init__(self, embedder: TextEmbedder | None = None) -> None:
        self._embedder = embedder
        self._phrases = sorted(RELATION_PHRASES)
        self._phrase_vectors: np.ndarray | None = None

    def prepare(self) -> None:
        """Embed the known phrasings now (loading the embedder's model), not at a command's.

        A node calls this when its map arrives, so the first unknown phrase pays nothing.
        """
        if self._embedder is not None and self._phrase_vectors is None:
            self._phrase_vectors = self._embedder.embed(self._phrases)

    def resolve(self, phrase: str, grounds: int | None = None) -> str:
        """Return the canonical relation name for ``phrase``.

        ``grounds``, when given, limits an embedding match to relations taking that many
        ground landmarks (an unknown one-ground phrase never becomes "between").
        """
        known = lookup_relation(phrase)
        if known is not None:
            return known
        text = _normalize_phrase(phrase)
        if not text:
            raise SpatialRelationError(
                "the spatial relation is empty; use one of: " + ", ".join(RELATIONS)
            )
        if self._embedder is None:
            raise SpatialRelationError(
                f"unknown spatial relation {phrase!r}; use one of: {', '.join(RELATIONS)}"
            )
        self.prepare()
        assert self._phrase_vectors is not None
        similarities = self._phrase_vectors @ self._embedder.embed([text])[0]
        # Sentence embeddings barely tell "left" from "right": a shared direction word counts.
        words = set(re.findall(r"[a-z]+", text))
        bonus = np.array([
            _KEYWORD_BONUS if words & _DIRECTION_WORDS & set(p.replace("-", " ").split()) else 0.0
            for p in self._phrases
        ])
        similarities = similarities + bonus
        if grounds is not None:
            allowed = np.array(
                [ground_count(RELATION_PHRASES[p]) == grounds for p in self._phrases]
            )
            similarities = np.where(allowed, similarities, -np.inf)
        best = int(np.argmax(similarities))
        return RELATION_PHRASES[self._phrases[best]]


def satisfies(
    relation: str,
    figure_xy: tuple[float, float],
    ground_xys: Sequence[tuple[float, float]],
    robot_xy: tuple[float, float],
    max_distance_m: float = DEFAULT_MAX_DISTANCE_M,
) -> bool:
    """Return whether a figure at ``figure_xy`` stands in ``relation`` to the ground(s).

    ``relation`` is a canonical name (see :data:`RELATIONS`); the geometry is the one in this
    module's docstring. ``robot_xy`` matters only for the viewpoint relations.
    """
    if relation not in RELATIONS and relation not in EXTRA_RELATIONS:
        raise SpatialRelationError(
            f"unknown spatial relation {relation!r}; use one of: "
            f"{', '.join((*RELATIONS, *EXTRA_RELATIONS))}"
        )
    expected = ground_count(relation)
    if len(ground_xys) != expected:
        raise SpatialRelationError(
            f"the relation {relation!r} takes {expected} ground landmark(s), got "
            f"{len(ground_xys)}; "
            + ("say 'between X and Y'" if expected == 2 else "name one reference landmark")
        )
    figure = np.asarray(figure_xy, dtype=float)
    if relation == "between":
        return _between(figure, np.asarray(ground_xys[0], float), np.asarray(ground_xys[1], float),
                        max_distance_m)
    ground = np.asarray(ground_xys[0], dtype=float)
    figure_vector = figure - ground
    distance = float(np.hypot(*figure_vector))
    if distance > max_distance_m:
        return False
    if relation in NEAR_RELATIONS:
        return True
    if relation == "at":
        return distance <= AT_DISTANCE_FRACTION * max_distance_m
    if distance < _EPSILON:
        return False
    if relation in _CARDINAL_WEDGES:
        direction, half_angle = _CARDINAL_WEDGES[relation]
        cosine = float(figure_vector @ np.asarray(direction)) / distance
        return cosine > math.cos(math.radians(half_angle)) + _EPSILON
    ground_vector = np.asarray(robot_xy, dtype=float) - ground
    ground_length = float(np.hypot(*ground_vector))
    if ground_length < _EPSILON:
        return False
    cross = float(ground_vector[0] * figure_vector[1] - ground_vector[1] * figure_vector[0])
    cosine = float(ground_vector @ figure_vector) / (ground_length * distance)
    sine = cross / (ground_length * distance)
    if relation == "right of":
        return sine > _EPSILON
    if relation == "left of":
        return sine < -_EPSILON
    if relation == "in front of":
        return cosine > _EPSILON
    if relation == "behind":
        return cosine < -_EPSILON
    # opposite to: within 45 degrees of -g.
    return cosine < -math.cos(math.radians(45.0)) - _EPSILON


def _between(figure: np.ndarray, first: np.ndarray, second: np.ndarray, width_m: float) -> bool:
    """Return whether ``figure`` lies in the strip between two grounds, near their segment."""
    segment = second - first
    length_squared = float(segment @ segment)
    if length_squared < _EPSILON:
        return False
    t = float((figure - first) @ segment) / length_squared
    if not _EPSILON < t < 1.0 - _EPSILON:
        return False
    offset = figure - (first + t * segment)
    return float(np.hypot(*offset)) <= width_m
