"""The on-disk landmark embedding cache (core/embeddings.py EmbeddingCache, core/reg.py).

A fake embedder counts its calls: a second ranker over the same landmarks embeds nothing; a
changed landmark text, text mode or model identity misses; a corrupt or mismatching entry is
ignored with a warning and rewritten; concurrent writers leave a whole entry.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from lang2ltl2_grounding.core.embeddings import (
    CACHE_DIR_ENV,
    DEFAULT_CACHE_DIR,
    EmbeddingCache,
    RemoteEmbedder,
    SentenceTransformerEmbedder,
    normalize_rows,
    resolve_cache_dir,
)
from lang2ltl2_grounding.core.reg import LandmarkRanker
from semantic_map.core.model import Landmark


class CountingEmbedder:
    """Deterministic unit vectors from a hash of each text; counts the texts it embeds."""

    def __init__(self, model: str = "fake-v1", dimension: int = 16) -> None:
        self.model = model
        self.dimension = dimension
        self.calls = 0
        self.texts = 0

    def identity(self) -> dict[str, Any]:
        return {"backend": "fake", "model": self.model, "normalization": "l2"}

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        self.calls += 1
        self.texts += len(texts)
        rows = []
        for text in texts:
            seed = int.from_bytes(hashlib.sha256(f"{self.model}:{text}".encode()).digest()[:8])
            rows.append(np.random.default_rng(seed).standard_normal(self.dimension))
        return normalize_rows(np.array(rows))


class AnonymousEmbedder(CountingEmbedder):
    """An embedder that cannot say what model it is (no ``identity``)."""

    identity = None  # type: ignore[assignment]


def _landmarks(bakery_name: str = "Bread & Co") -> list[Landmark]:
    return [
        Landmark("bread_co", bakery_name, {"shop": "bakery"}, 0.0, 0.0, "w0"),
        Landmark("citibank", "Citibank", {"amenity": "bank"}, 10.0, 0.0, "w1"),
        Landmark("seybolt_park", "Seybolt Park", {"leisure": "park"}, 20.0, 0.0, "w2"),
    ]


class Warnings:
    def __init__(self) -> None:
        self.messages: list[str] = []

    def __call__(self, message: str) -> None:
        self.messages.append(message)


def _ranker(cache: EmbeddingCache, embedder: CountingEmbedder | None = None,
            text_mode: str = "both", landmarks: list[Landmark] | None = None) -> LandmarkRanker:
    return LandmarkRanker(landmarks or _landmarks(), embedder or CountingEmbedder(),
                          min_similarity=-1.0, text_mode=text_mode, cache=cache)


def test_a_second_build_embeds_nothing_and_ranks_the_same(tmp_path: Path) -> None:
    cache = EmbeddingCache(tmp_path)
    first_embedder = CountingEmbedder()
    first = _ranker(cache, first_embedder)
    assert first.cache_hit is False and first_embedder.calls == 1  # distinct texts, one call
    assert len(list(tmp_path.glob("*.npy"))) == 1 and len(list(tmp_path.glob("*.json"))) == 1
    second_embedder = CountingEmbedder()
    second = _ranker(cache, second_embedder)
    assert second.cache_hit is True
    assert second_embedder.calls == 0
    for ours, theirs in zip(first._views, second._views, strict=True):
        np.testing.assert_array_equal(ours, theirs)
    assert first.rank("the bakery", 3) == second.rank("the bakery", 3)


@pytest.mark.parametrize("change", ["landmark text", "text mode", "model id"])
def test_a_changed_input_misses(tmp_path: Path, change: str) -> None:
    cache = EmbeddingCache(tmp_path)
    _ranker(cache)
    embedder = CountingEmbedder("fake-v2" if change == "model id" else "fake-v1")
    ranker = _ranker(
        cache, embedder,
        text_mode="text" if change == "text mode" else "both",
        landmarks=_landmarks("Bread and Company") if change == "landmark text" else None)
    assert ranker.cache_hit is False
    assert embedder.calls >= 1
    assert len(list(tmp_path.glob("*.npy"))) == 2


@pytest.mark.parametrize("damage", ["truncated", "garbage", "bad sidecar", "wrong shape",
                                    "sidecar only"])
def test_a_corrupt_entry_is_ignored_with_a_warning_and_rewritten(
        tmp_path: Path, damage: str) -> None:
    _ranker(EmbeddingCache(tmp_path))
    array_path = next(tmp_path.glob("*.npy"))
    sidecar_path = array_path.with_suffix(".json")
    good = array_path.read_bytes()
    if damage == "truncated":
        array_path.write_bytes(good[: len(good) // 2])
    elif damage == "garbage":
        array_path.write_bytes(b"\x93NUMPY not really" * 10)
    elif damage == "bad sidecar":
        sidecar_path.write_text("{not json")
    elif damage == "wrong shape":  # a valid .npy with a matching checksum, of the wrong shape
        import io
        import json

        buffer = io.BytesIO()
        np.save(buffer, np.zeros((1, 2, 16), dtype=np.float32))
        array_path.write_bytes(buffer.getvalue())
        sidecar = json.loads(sidecar_path.read_text())
        sidecar["sha256"] = hashlib.sha256(buffer.getvalue()).hexdigest()
        sidecar_path.write_text(json.dumps(sidecar))
    else:
        array_path.unlink()
    warnings = Warnings()
    embedder = CountingEmbedder()
    ranker = _ranker(EmbeddingCache(tmp_path, warn=warnings), embedder)
    assert ranker.cache_hit is False and embedder.calls == 1
    assert len(warnings.messages) == 1
    assert "ignoring the embedding cache entry" in warnings.messages[0]
    assert array_path.read_bytes() == good  # rewritten whole
    again = CountingEmbedder()
    assert _ranker(EmbeddingCache(tmp_path, warn=warnings), again).cache_hit is True
    assert again.calls == 0 and len(warnings.messages) == 1


def test_an_entry_whose_array_belongs_to_another_key_is_not_trusted(tmp_path: Path) -> None:
    cache = EmbeddingCache(tmp_path)
    _ranker(cache)
    _ranker(cache, CountingEmbedder("fake-v2"))
    first, second = sorted(tmp_path.glob("*.npy"))
    first.write_bytes(second.read_bytes())  # the sidecar's checksum no longer matches
    warnings = Warnings()
    hits = [_ranker(EmbeddingCache(tmp_path, warn=warnings), CountingEmbedder(model)).cache_hit
            for model in ("fake-v1", "fake-v2")]
    assert hits.count(False) == 1 and len(warnings.messages) == 1


def test_an_embedder_without_identity_is_never_cached(tmp_path: Path) -> None:
    cache = EmbeddingCache(tmp_path)
    embedder = AnonymousEmbedder()
    ranker = LandmarkRanker(_landmarks(), embedder, cache=cache)
    assert ranker.cache_hit is None and embedder.calls == 1
    assert not list(tmp_path.iterdir())


def test_the_constructor_without_a_cache_embeds_as_before(tmp_path: Path) -> None:
    embedder = CountingEmbedder()
    ranker = LandmarkRanker(_landmarks(), embedder, 0.0, "m", "description")
    assert ranker.cache_hit is None and embedder.calls == 1


def test_an_unwritable_folder_warns_and_grounds_anyway(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    warnings = Warnings()
    ranker = _ranker(EmbeddingCache(blocker / "cache", warn=warnings))
    assert ranker.cache_hit is False and ranker.rank("the park", 1)
    assert len(warnings.messages) == 1 and "could not write" in warnings.messages[0]


def _write_entry(folder: str, seed: int, rounds: int) -> None:
    cache = EmbeddingCache(folder)
    rng = np.random.default_rng(seed)
    for _ in range(rounds):
        views = [normalize_rows(rng.standard_normal((500, 64))) for _ in range(2)]
        cache.store("k" * 64, views, {"writer": seed})


def test_concurrent_writers_leave_a_whole_entry(tmp_path: Path) -> None:
    folder = str(tmp_path)
    context = multiprocessing.get_context("fork")
    processes = [context.Process(target=_write_entry, args=(folder, seed, 10))
                 for seed in range(3)]
    threads = [threading.Thread(target=_write_entry, args=(folder, 10 + seed, 10))
               for seed in range(2)]
    for worker in [*processes, *threads]:
        worker.start()
    seen = 0
    reader = EmbeddingCache(tmp_path, warn=lambda _message: None)
    while any(process.is_alive() for process in processes) or any(t.is_alive() for t in threads):
        loaded = reader.load("k" * 64, 2, 500)  # a torn read would raise or mismatch
        if loaded is not None:
            seen += 1
            assert all(view.shape == (500, 64) and np.all(np.isfinite(view)) for view in loaded)
    for worker in [*processes, *threads]:
        worker.join()
    assert all(process.exitcode == 0 for process in processes)
    assert sorted(path.name for path in tmp_path.iterdir()) == ["k" * 64 + ".json",
                                                                "k" * 64 + ".npy"]
    array = np.load(tmp_path / ("k" * 64 + ".npy"), allow_pickle=False)
    assert array.shape == (2, 500, 64)  # whole, never torn; the last rename wins
    # The final pair may come from two writers (array of one, sidecar of another): then the
    # checksum says so and the entry is a miss, never wrong vectors.
    final = EmbeddingCache(tmp_path, warn=lambda _message: None).load("k" * 64, 2, 500)
    if final is not None:
        np.testing.assert_array_equal(np.stack(final), array)


def test_resolve_cache_dir(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(CACHE_DIR_ENV, raising=False)
    assert resolve_cache_dir(None) == Path(DEFAULT_CACHE_DIR).expanduser()
    assert resolve_cache_dir(DEFAULT_CACHE_DIR) == Path(DEFAULT_CACHE_DIR).expanduser()
    assert resolve_cache_dir("") is None
    assert resolve_cache_dir(str(tmp_path)) == tmp_path
    monkeypatch.setenv(CACHE_DIR_ENV, str(tmp_path / "env"))
    assert resolve_cache_dir(None) == tmp_path / "env"
    assert resolve_cache_dir(DEFAULT_CACHE_DIR) == tmp_path / "env"
    assert resolve_cache_dir(str(tmp_path / "given")) == tmp_path / "given"
    monkeypatch.setenv(CACHE_DIR_ENV, "")
    assert resolve_cache_dir(None) is None


def test_the_real_embedders_identities_name_model_and_files(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text("{}")
    (tmp_path / "model.safetensors").write_bytes(b"weights v1")
    (tmp_path / "README.md").write_text("a card")
    embedded = SentenceTransformerEmbedder(model_path=str(tmp_path)).identity()
    assert embedded["backend"] == "embedded" and embedded["normalization"] == "l2"
    assert set(embedded["files"]) == {"config.json", "model.safetensors"}
    assert embedded["model_path"] == str(tmp_path.resolve())
    remote = RemoteEmbedder("http://127.0.0.1:9/v1/", "text-embedding-3-small").identity()
    assert remote == {"backend": "remote", "base_url": "http://127.0.0.1:9/v1",
                      "model": "text-embedding-3-small", "normalization": "l2"}
    other = RemoteEmbedder("http://127.0.0.1:9/v1", "other-model").identity()
    assert EmbeddingCache.key(remote, "both", [["a"]]) != EmbeddingCache.key(
        other, "both", [["a"]])
