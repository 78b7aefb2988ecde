"""A Helsinki-sized synthetic map and a word-count embedder for the spatial search tests.

1,700 landmarks on a 2 km square: 25 hotels, 50 pubs, 200 restaurants and shops of other
kinds, and one restaurant "Brasserie Le Havre" at (500, 500) with, within 60 m of it, only a
hotel 21 m east (the hotel REG ranks last of the 25 for "the hotel": its long name scores
lowest in the description views, and in the kind view, where every hotel is "a hotel", the
tie goes to the smaller id), a bakery 10 m east and a pub 20 m west.
"""

from __future__ import annotations

import re
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np
from semantic_map.core.model import Landmark, SemanticMap, Waypoint

KEYWORDS = ("hotel", "pub", "restaurant", "bakery", "brasserie", "shop")
STOPWORDS = frozenset({"the", "a", "an", "called", "of", "amenity", "tourism", "shop", "name"})
NOISE_DIMENSIONS = 16
BRASSERIE = (500.0, 500.0)
TARGET_HOTEL = "hotel_zeta_borealis_kamppi_grand_seaside_palace"
BAKERY = "bakery_ita"
PUB_WEST = "pub_lansi"


class WordEmbedder:
    """Deterministic embeddings (tests only): one dimension per keyword, other words hashed.

    "the hotel" is the hotel dimension alone; a hotel's similarity to it falls with the other
    words of its texts, so hotels with long names rank low; a bakery or pub scores 0.
    """

    def __init__(self) -> None:
        self.calls: list[int] = []

    def identity(self) -> dict[str, Any]:
        return {"backend": "test-words", "dimensions": len(KEYWORDS) + NOISE_DIMENSIONS}

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        self.calls.append(len(texts))
        rows = np.zeros((len(texts), len(KEYWORDS) + NOISE_DIMENSIONS), dtype=np.float32)
        for row, text in enumerate(texts):
            for word in re.findall(r"[a-z]+", text.lower()):
                if word in KEYWORDS:
                    rows[row, KEYWORDS.index(word)] += 1.0
                elif word not in STOPWORDS:
                    rows[row, len(KEYWORDS) + zlib.crc32(word.encode()) % NOISE_DIMENSIONS] += 0.5
            if not rows[row].any():
                rows[row, -1] = 1.0
        return rows / np.linalg.norm(rows, axis=1, keepdims=True)


_SYLLABLES = ("ka", "lo", "mi", "ne", "ru", "sa", "ti", "vo", "ha", "ju", "pe", "ou")


def _word(number: int) -> str:
    word = ""
    while True:
        word += _SYLLABLES[number % len(_SYLLABLES)]
        number //= len(_SYLLABLES)
        if not number:
            return word.capitalize()


def helsinki_like_map() -> SemanticMap:
    """Return the synthetic city (deterministic)."""
    rng = np.random.default_rng(23)
    kinds = ([("tourism", "hotel")] * 24 + [("amenity", "pub")] * 49
             + [("amenity", "restaurant")] * 200 + [("shop", "bakery")] * 100
             + [("shop", "clothes")] * 700 + [("amenity", "cafe")] * 623)
    landmarks: list[Landmark] = []
    for number, (key, value) in enumerate(kinds):
        while True:
            x, y = rng.uniform(0.0, 2000.0, size=2)
            if np.hypot(x - BRASSERIE[0], y - BRASSERIE[1]) > 60.0:
                break
        extra = " ".join(_word(number * 7 + i) for i in range(number % 3))
        name = f"{value.capitalize()} {_word(number)} {extra}".strip()
        landmark_id = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
        landmarks.append(Landmark(landmark_id, name, {key: value}, float(x), float(y), "w0"))
    landmarks += [
        Landmark("brasserie_le_havre", "Brasserie Le Havre", {"amenity": "restaurant"},
                 *BRASSERIE, "w0"),
        Landmark(TARGET_HOTEL, "Hotel Zeta Borealis Kamppi Grand Seaside Palace",
                 {"tourism": "hotel"}, BRASSERIE[0] + 21.0, BRASSERIE[1], "w0"),
        Landmark(BAKERY, "Bakery Ita", {"shop": "bakery"}, BRASSERIE[0] + 10.0, BRASSERIE[1],
                 "w0"),
        Landmark(PUB_WEST, "Pub Lansi", {"amenity": "pub"}, BRASSERIE[0] - 20.0, BRASSERIE[1],
                 "w0"),
    ]
    by_id = {landmark.id: landmark for landmark in landmarks}
    assert len(by_id) == len(landmarks), "synthetic landmark ids must be unique"
    return SemanticMap("helsinki_like", {"w0": Waypoint("w0", 0.0, 0.0)}, [], by_id)
