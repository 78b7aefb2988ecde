"""Landmark ids: DESIGN.md's rule that turns a landmark name into an LTL proposition.

The rule: Unicode-normalize the name (NFKD), drop what is not ASCII (so accents go), lower-case,
replace each run of characters outside ``[a-z0-9]`` by ``_``, trim ``_`` at both ends, and prefix
``lm_`` when the result starts with a digit. Clashing ids get ``_2``, ``_3``... in a fixed order
(OSM element id for OSM imports, file order otherwise).
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable

__all__ = ["PROPOSITION_PATTERN", "assign_landmark_ids", "is_landmark_id", "landmark_id"]

#: What every grounded proposition (landmark id) looks like.
PROPOSITION_PATTERN = re.compile(r"^[a-z][a-z0-9_]*$")

_NOT_ALNUM = re.compile(r"[^a-z0-9]+")
#: The id of a name with no letter or digit at all (e.g. "---" or a name in a non-Latin script
#: that has no ASCII decomposition); clashes then number it like any other.
EMPTY_NAME_ID = "landmark"


def landmark_id(name: str) -> str:
    """Return the landmark id of ``name`` per DESIGN.md ("Pääposti" -> "paaposti").

    A name with no ASCII letter or digit left after normalization gets ``"landmark"``, so the
    result is always a valid proposition (``[a-z][a-z0-9_]*``).
    """
    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode("ascii")
    slug = _NOT_ALNUM.sub("_", ascii_name.lower()).strip("_")
    if not slug:
        return EMPTY_NAME_ID
    if slug[0].isdigit():
        return f"lm_{slug}"
    return slug


def assign_landmark_ids(names: Iterable[str], taken: Iterable[str] = ()) -> list[str]:
    """Return one unique id per name, in the given order; clashes get ``_2``, ``_3``...

    The first name with a given id keeps it, the second gets ``<id>_2`` and so on; a suffixed id
    that is itself taken (by an earlier name or by ``taken``) moves on to the next number, so the
    result never repeats an id. ``taken`` holds ids already used elsewhere in the map.
    """
    used: set[str] = set(taken)
    result: list[str] = []
    for name in names:
        base = landmark_id(name)
        candidate = base
        number = 1
        while candidate in used:
            number += 1
            candidate = f"{base}_{number}"
        used.add(candidate)
        result.append(candidate)
    return result


def is_landmark_id(text: str) -> bool:
    """Return whether ``text`` is a valid landmark id (a grounded proposition)."""
    return PROPOSITION_PATTERN.match(text) is not None
