"""Relation phrasings the SRER reads beyond ``core/relations.py``, and phrases it refuses.

:data:`EXTRA_RELATION_PHRASES` are everyday English ways of saying one of the known relations
that the map-independent lexicon of ``core/relations.py`` does not list (it stays the paper's
list, shared with SPG); :func:`~lang2ltl2_grounding.core.srer.roles.canonical_relation` reads
both. :data:`UNSUPPORTED_RELATION_PHRASES` are relations the system has no geometry for and
whose nearest known relation by embedding would be wrong, often its opposite ("far from" is
close to "near" as text): a command using one is refused, naming the phrase.
"""

from __future__ import annotations

__all__ = ["EXTRA_RELATION_PHRASES", "NON_SPATIAL_WORDS", "READ_RELATION_PHRASES",
           "UNSUPPORTED_RELATION_PHRASES", "VIEWER_SIDE_PHRASES"]


def _build() -> dict[str, str]:
    phrases: dict[str, str] = {}
    for side in ("left", "right"):
        for template in ("on the {s} of", "to the {s} hand of", "on the {s}hand side of",
                         "to the {s}hand side of", "{s}hand side of", "on your {s} of",
                         "{s}ward of", "to the {s}"):
            phrases[template.format(s=side)] = f"{side} of"
    for phrase in ("in front", "out in front of", "on the front side of",
                   "at the front side of", "in the front side of", "to the front of",
                   "on the front of", "up front of"):
        phrases[phrase] = "in front of"
    for phrase in ("back of", "out back of", "in the back of", "on the back side of",
                   "at the back side of", "at the rear side of", "on the rear side of",
                   "behind of", "to the rear"):
        phrases[phrase] = "behind"
    for phrase in ("across the way from", "on the opposite side from", "across",
                   "over the road from", "over the street from", "across the square from",
                   "across the plaza from", "across the avenue from", "opposite side of",
                   "on the other side from", "straight across from", "facing towards",
                   "facing toward", "face to face with"):
        phrases[phrase] = "opposite to"
    for phrase in ("near by", "nearish", "not far away from", "in proximity to",
                   "in the proximity of", "in the vicinity", "within reach of",
                   "in the neighbourhood of", "around", "within walking distance of",
                   "a short walk from", "a few steps from", "a stone's throw from",
                   "close-by", "in the surroundings of"):
        phrases[phrase] = "near"
    for phrase in ("next door to", "flanking", "side by side with", "along", "along side",
                   "along side of", "alongside of", "at the side of", "by the side of",
                   "to the side of", "on the side of", "next", "right alongside"):
        phrases[phrase] = "next to"
    for phrase in ("adjacent", "abutting", "contiguous to", "neighboring", "neighbouring",
                   "touching", "up against", "flush against", "adjoining to", "bordering on",
                   "neighbor to", "neighbour to", "right up against"):
        phrases[phrase] = "adjacent to"
    for phrase in ("close by to", "closely to", "close up to", "closer to", "pretty close to",
                   "super close to", "quite close to", "really close to", "close beside"):
        phrases[phrase] = "close to"
    for phrase in ("over by", "out by", "along by", "on by", "up by"):
        phrases[phrase] = "by"
    for phrase in ("sandwiched between", "squeezed between", "somewhere between",
                   "right between", "in the middle between", "smack between",
                   "wedged between", "halfway in between", "in the space between",
                   "betwixt", "right in between", "in the middle of"):
        phrases[phrase] = "between"
    for phrase in ("right at", "over at", "out at", "just at", "located at", "at the site of",
                   "on the site of", "at the spot of", "on the grounds of"):
        phrases[phrase] = "at"
    for direction in ("north", "south", "east", "west"):
        for template in ("{d}ward of", "{d}wards of", "{d}erly of", "{d} away from",
                         "in the {d} of", "to the {d} from", "on the {d} from",
                         "towards the {d} of", "toward the {d} of", "to the {d}"):
            phrases[template.format(d=direction)] = f"{direction} of"
    for first in ("north", "south"):
        for second in ("east", "west"):
            for spelling in (f"{first}{second}", f"{first} {second}", f"{first}-{second}"):
                for template in ("{d}ward of", "{d}erly of", "in the {d} of",
                                 "to the {d} from", "towards the {d} of", "to the {d}"):
                    phrases[template.format(d=spelling)] = f"{first}{second} of"
    return phrases


#: More phrasings of the known relations (lower case) -> canonical name.
EXTRA_RELATION_PHRASES: dict[str, str] = _build()

#: Phrasings of the viewpoint relations by the viewer's side (``core/relations.py``: "in front
#: of" is the robot's side of the ground, "behind" the far side). Added after the committed
#: tagger was trained, so its generator does not draw them; the tagger marks them as relation
#: words all the same, and they are read here instead of by embedding, which put "on the near
#: side of" with "next to" and "beyond" with "near".
VIEWER_SIDE_PHRASES: dict[str, str] = {
    "on the near side of": "in front of", "on this side of": "in front of",
    "this side of": "in front of", "on your side of": "in front of",
    "on the robot's side of": "in front of", "on the nearer side of": "in front of",
    "on the close side of": "in front of", "near side of": "in front of",
    "beyond": "behind", "past": "behind", "just past": "behind", "just beyond": "behind",
    "on the far side of": "opposite to", "at the far side of": "opposite to",
}

#: Relation phrases with no geometry here, refused by name (lower case).
UNSUPPORTED_RELATION_PHRASES: frozenset[str] = frozenset({
    "far from", "far away from", "away from", "not near", "not close to", "not next to",
    "nowhere near", "a long way from", "distant from", "inside", "inside of", "within",
    "in", "into", "on top of", "on", "under", "underneath", "beneath", "below", "above",
    "over", "outside", "outside of", "except", "other than", "apart from", "instead of",
    "unlike", "like", "similar to", "the same as", "farthest from", "furthest from",
    "miles away from", "miles from", "nowhere close to", "a long way away from",
})

#: Words that make an unlisted relation phrase one of distance away, comparison, ownership or
#: vertical order, which no known relation means ("miles away from", "owned by", "bigger
#: than", "on top of"): such a phrase is refused even when its embedding is close to a known
#: relation's (sentence embeddings put "far from" next to "near").
NON_SPATIAL_WORDS: frozenset[str] = frozenset({
    "far", "away", "mile", "miles", "kilometers", "kilometres", "than", "like", "unlike",
    "owned", "run", "made", "full", "style", "belonging", "belongs", "named", "called",
    "top", "under", "underneath", "beneath", "below", "above", "inside", "outside",
    "except", "instead", "without", "not", "never", "nowhere", "least",
})

#: Every phrasing the recognizer reads besides ``core/relations.py``'s.
READ_RELATION_PHRASES: dict[str, str] = {**EXTRA_RELATION_PHRASES, **VIEWER_SIDE_PHRASES}
