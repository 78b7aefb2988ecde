"""REG (core/reg.py, core/embeddings.py): ranking landmarks by embedding similarity.

The Boston checks use the Lang2LTL Boston landmarks (the bundled demo map's), built here as a
SemanticMap in code so the test does not depend on the map files.
"""

from __future__ import annotations

import io
import json
import urllib.error

import numpy as np
import pytest
from lang2ltl2_grounding.core.embeddings import (
    RemoteEmbedder,
    SentenceTransformerEmbedder,
    make_embedder,
)
from lang2ltl2_grounding.core.errors import NoLandmarkMatchError, RemoteBackendError
from lang2ltl2_grounding.core.reg import LandmarkRanker, landmark_description, landmark_kind
from lang2ltl2_grounding.core.remote_http import OpenAICompatibleClient, RemoteOptions
from semantic_map.core.model import Caption, Landmark

#: Boston landmarks of osm_landmarks/boston.json (kind tags only; enough for REG).
BOSTON = {
    "Jiaho supermarket": {"shop": "supermarket", "addr:street": "Washington Street"},
    "Citi Performing Arts Center": {"building": "yes"},
    "Happy Lamb Hot Pot": {"cuisine": "chinese", "amenity": "restaurant"},
    "Panera Bread": {"cuisine": "sandwich", "amenity": "fast_food", "brand": "Panera Bread"},
    "Emerson College - Little Building": {"building": "yes", "amenity": "college"},
    "Wilbur Theatre": {"amenity": "theatre"},
    "Dumpling Cafe": {"cuisine": "chinese", "amenity": "restaurant"},
    "Wang Theater": {"amenity": "theatre"},
    "Tufts University School of Medicine": {"amenity": "school"},
    "Boston Kitchen Pizza": {"cuisine": "pizza;subs;italian", "amenity": "restaurant"},
    "St. James Church": {"building": "yes", "amenity": "place_of_worship"},
    "Montien": {"cuisine": "thai", "amenity": "restaurant"},
    "Citibank": {"amenity": "bank"},
    "Chinatown": {},
    "Genki Ya": {"cuisine": "sushi", "amenity": "restaurant"},
    "Seybolt Park": {"leisure": "park"},
    "Pho Pasteur": {"cuisine": "vietnamese", "amenity": "restaurant"},
    "Dunkin' Donuts": {"cuisine": "donut;coffee", "amenity": "fast_food"},
    "HI Boston": {"tourism": "hostel"},
    "Joy Luck Hot Pot": {"cuisine": "thai", "amenity": "restaurant"},
    "Empire Garden Restaurant": {"cuisine": "chinese", "amenity": "restaurant"},
}


def _landmark_id(name: str) -> str:
    import re

    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


@pytest.fixture(scope="module")
def embedder() -> SentenceTransformerEmbedder:
    return SentenceTransformerEmbedder()


@pytest.fixture(scope="module")
def boston(embedder: SentenceTransformerEmbedder) -> LandmarkRanker:
    landmarks = [
        Landmark(_landmark_id(name), name, tags, float(i), 0.0, f"wp_{i}")
        for i, (name, tags) in enumerate(BOSTON.items())
    ]
    return LandmarkRanker(landmarks, embedder, map_name="boston")


@pytest.mark.parametrize(
    ("expression", "expected"),
    [
        ("the supermarket", "jiaho_supermarket"),
        ("Panera Bread", "panera_bread"),
        ("Happy Lamb Hot Pot", "happy_lamb_hot_pot"),
        ("panera", "panera_bread"),
        ("the bank", "citibank"),
        ("the park", "seybolt_park"),
        ("the sushi place", "genki_ya"),
        ("the church", "st_james_church"),
        ("the hostel", "hi_boston"),
    ],
)
def test_boston_top_1(boston: LandmarkRanker, expression: str, expected: str) -> None:
    candidates = boston.rank(expression)
    assert candidates[0].landmark_id == expected, candidates[:3]


def test_hot_pot_restaurant_matches_a_hot_pot(boston: LandmarkRanker) -> None:
    top_two = {c.landmark_id for c in boston.rank("the hot pot restaurant", top_k=2)}
    assert top_two == {"happy_lamb_hot_pot", "joy_luck_hot_pot"}


def test_ranking_is_sorted_unit_cosine_and_top_k(boston: LandmarkRanker) -> None:
    candidates = boston.rank("the thai restaurant", top_k=5)
    assert len(candidates) == 5
    scores = [c.score for c in candidates]
    assert scores == sorted(scores, reverse=True)
    assert all(0.0 <= s <= 1.0 for s in scores)
    assert len(boston.rank("the thai restaurant")) == 10


@pytest.mark.parametrize("expression", ["the moon", "a volcano", "the ocean"])
def test_phrases_naming_nothing_raise(boston: LandmarkRanker, expression: str) -> None:
    with pytest.raises(NoLandmarkMatchError) as raised:
        boston.rank(expression)
    message = str(raised.value)
    assert f"no landmark in map 'boston' matches '{expression}'" in message
    assert "closest:" in message and "name a landmark of the map" in message


def test_threshold_separates_matches_from_non_matches(boston: LandmarkRanker) -> None:
    matches = [boston.similarities(p).max() for p in
               ("the supermarket", "Panera Bread", "the hot pot restaurant")]
    non_matches = [boston.similarities(p).max() for p in ("the moon", "a volcano")]
    assert min(matches) > boston.min_similarity + 0.1
    assert max(non_matches) < boston.min_similarity


def test_embeddings_are_unit_norm(embedder: SentenceTransformerEmbedder) -> None:
    vectors = embedder.embed(["a bakery", "the red car", "a bakery"])
    assert vectors.shape == (3, 384)
    assert np.allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-5)
    assert np.allclose(vectors[0], vectors[2])


def test_description_and_captions(embedder: SentenceTransformerEmbedder) -> None:
    jiaho = Landmark("jiaho_supermarket", "Jiaho supermarket", {"shop": "supermarket"}, 0, 0, "w")
    assert landmark_description(jiaho) == "a supermarket called Jiaho supermarket"
    car = Landmark("lm_1", "", {}, 0, 0, "w", captions=(Caption("a red car parked", "rendered"),))
    bench = Landmark("lm_2", "", {}, 5, 0, "w", captions=(Caption("a wooden bench", "rendered"),))
    ranker = LandmarkRanker([car, bench], embedder)
    assert ranker.rank("the red car")[0].landmark_id == "lm_1"
    assert ranker.rank("a bench")[0].landmark_id == "lm_2"


def test_a_phrase_that_is_a_name_ranks_that_landmark_first(
        embedder: SentenceTransformerEmbedder) -> None:
    shop = Landmark("alko_fabianinkatu", "Alko Fabianinkatu", {"shop": "alcohol"}, 0, 0, "w")
    street = Landmark("fabianinkatu", "Fabianinkatu", {"highway": "residential"}, 9, 0, "w")
    kirjatalo = Landmark("kirjatalo", "Kirjatalo", {"shop": "books"}, 5, 5, "w")
    kirjokanta = Landmark("kirjokanta", "Kirjokanta", {"shop": "craft"}, 6, 5, "w")
    ranker = LandmarkRanker([street, shop, kirjokanta, kirjatalo], embedder)
    for phrase, expected in [("alko fabianinkatu", "alko_fabianinkatu"),
                             ("the Kirjatalo", "kirjatalo"), ("Fabianinkatu", "fabianinkatu")]:
        best = ranker.rank(phrase)[0]
        assert (best.landmark_id, best.score) == (expected, 1.0), phrase
    assert ranker.score_landmarks("kirjatalo", ["kirjatalo"]) == {"kirjatalo": 1.0}
    assert ranker.rank("a bookshop")[0].score < 1.0  # a kind, not a name


def test_a_trade_s_shop_is_found_by_the_shop_and_by_the_trade(
        embedder: SentenceTransformerEmbedder) -> None:
    butcher = Landmark("lihakauppa", "Hakaniemen Lihakauppa", {"shop": "butcher"}, 0, 0, "w")
    kitchen = Landmark("astiataivas", "Astiataivas.fi", {"shop": "kitchen"}, 5, 0, "w")
    florist = Landmark("kukka", "Kukkakauppa Iris", {"shop": "florist"}, 9, 0, "w")
    assert [landmark_kind(lm) for lm in (butcher, kitchen)] == ["butcher shop", "kitchen shop"]
    ranker = LandmarkRanker([kitchen, butcher, florist], embedder)
    for phrase, expected in [("the butcher shop", "lihakauppa"), ("the butcher", "lihakauppa"),
                             ("the flower shop", "kukka"), ("the florist", "kukka")]:
        assert ranker.rank(phrase)[0].landmark_id == expected, phrase


def test_empty_map_and_empty_phrase(embedder: SentenceTransformerEmbedder) -> None:
    with pytest.raises(NoLandmarkMatchError, match="has no landmarks"):
        LandmarkRanker([], embedder, map_name="empty").rank("the bank")
    jiaho = Landmark("jiaho", "Jiaho", {}, 0, 0, "w")
    with pytest.raises(NoLandmarkMatchError, match="empty"):
        LandmarkRanker([jiaho], embedder).rank("  ")


# --- remote embedder, with a fake HTTP transport -------------------------------------------

class _FakeResponse(io.BytesIO):
    def __enter__(self) -> _FakeResponse:
        return self

    def __exit__(self, *args: object) -> None:
        self.close()


def _fake_opener(answers: list[object], seen: list[dict]):  # noqa: ANN202
    def opener(request, timeout):  # noqa: ANN001, ANN202
        seen.append({"url": request.full_url, "body": json.loads(request.data),
                     "auth": request.get_header("Authorization"), "timeout": timeout})
        answer = answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return _FakeResponse(json.dumps(answer).encode())
    return opener


def test_remote_embedder_posts_and_normalizes(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TEST_EMBEDDING_KEY", "secret")
    seen: list[dict] = []
    answer = {"data": [{"index": 1, "embedding": [0.0, 2.0]}, {"index": 0, "embedding": [3, 4]}]}
    client = OpenAICompatibleClient(
        RemoteOptions("http://127.0.0.1:9/v1", "emb", "TEST_EMBEDDING_KEY", timeout_s=5),
        opener=_fake_opener([urllib.error.URLError("refused"), answer], seen),
        sleep=lambda _: None)
    vectors = RemoteEmbedder("unused", "unused", client=client).embed(["x", "y"])
    assert np.allclose(vectors, [[0.6, 0.8], [0.0, 1.0]])
    assert seen[-1]["url"] == "http://127.0.0.1:9/v1/embeddings"
    assert seen[-1]["body"] == {"model": "emb", "input": ["x", "y"]}
    assert seen[-1]["auth"] == "Bearer secret" and seen[-1]["timeout"] == 5
    assert len(seen) == 2  # one retry after the connection error


def test_remote_embedder_gives_up_with_a_clear_error() -> None:
    seen: list[dict] = []
    client = OpenAICompatibleClient(
        RemoteOptions("http://127.0.0.1:9/v1", "emb", max_retries=2),
        opener=_fake_opener([urllib.error.URLError("refused")] * 3, seen), sleep=lambda _: None)
    with pytest.raises(RemoteBackendError, match="after 3 attempt"):
        RemoteEmbedder("unused", "unused", client=client).embed(["x"])
    with pytest.raises(RemoteBackendError, match="needs base_url and model"):
        make_embedder("remote")
    with pytest.raises(RemoteBackendError, match="not an http"):
        RemoteEmbedder("ftp://x", "m")
