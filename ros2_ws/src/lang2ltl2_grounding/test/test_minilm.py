"""The shared, compiled MiniLM (core/minilm.py) against the libraries it stands in for.

The compiled encoder must give what transformers' own BERT gives (every layer), its
tokenization what ``AutoTokenizer`` gives, and its sentence embeddings what the
sentence-transformers library gives for all-MiniLM-L6-v2; a process that finds the compiled
file must not import transformers at all.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch
from lang2ltl2_grounding.core import minilm as minilm_module
from lang2ltl2_grounding.core.model_files import packaged_model_path

COMMANDS = [
    ["go", "to", "the", "cafe"],
    ["visit", "Pääposti", ",", "then", "the", "right-hand", "side", "of", "Café", "Ekberg"],
    ["always", "avoid", "the", "crowded", "restaurant", "near", "the", "cafe", "until",
     "you", "reach", "paris"],
    ["x"],
]
SENTENCES = [
    "Holiday Inn, a hotel on Elielinaukio",
    "a red car",
    "amenity: restaurant; cuisine: pizza; name: Ravintola Pääposti",
    # over 256 word pieces: sentence-transformers truncates at its max_seq_length
    " ".join(["the bakery next to the old bank on the corner"] * 40),
]


@pytest.fixture(scope="module")
def compiled_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("minilm")


@pytest.fixture()
def fresh(monkeypatch: pytest.MonkeyPatch, compiled_dir: Path) -> Path:
    """A process-wide cache emptied for the test, the compiled file in a folder of its own."""
    monkeypatch.setattr(minilm_module, "_LOADED", {})
    monkeypatch.setenv(minilm_module.MINILM_CACHE_DIR_ENV, str(compiled_dir))
    return compiled_dir


def _reference():
    from transformers import AutoModel, AutoTokenizer

    folder = packaged_model_path()
    return AutoTokenizer.from_pretrained(folder), AutoModel.from_pretrained(folder).eval()


def test_compiled_encoder_matches_transformers_on_every_layer(fresh: Path) -> None:
    model = minilm_module.load_minilm()
    assert model.compiled
    assert list(fresh.glob("minilm-*.pt")), "the compiled encoder was not stored"
    tokenizer, reference = _reference()
    for batch in (COMMANDS, COMMANDS[:1], COMMANDS[1:3]):
        ours = model.tokenize_words(batch)
        theirs = tokenizer(batch, is_split_into_words=True, padding=True, truncation=True,
                           return_tensors="pt")
        assert torch.equal(ours.input_ids, theirs["input_ids"])
        assert torch.equal(ours.attention_mask, theirs["attention_mask"])
        assert ours.word_ids == [theirs.word_ids(row) for row in range(len(batch))]
        with torch.inference_mode():
            want = torch.stack(reference(**theirs, output_hidden_states=True).hidden_states)
        got = model.hidden_states(ours)
        assert got.shape == want.shape == (7, len(batch), ours.input_ids.shape[1], 384)
        assert torch.allclose(got, want, atol=1e-5)


def test_sentence_embeddings_equal_the_sentence_transformers_library(fresh: Path) -> None:
    from sentence_transformers import SentenceTransformer

    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    library = SentenceTransformer(packaged_model_path(), device="cpu")
    want = torch.from_numpy(library.encode(SENTENCES, normalize_embeddings=True))
    got = minilm_module.load_minilm().sentence_embeddings(SENTENCES)
    assert got.shape == want.shape == (len(SENTENCES), 384)
    assert torch.allclose(got, want, atol=1e-5), (got - want).abs().max()
    assert torch.allclose(got.norm(dim=1), torch.ones(len(SENTENCES)), atol=1e-5)


def test_a_process_with_the_compiled_file_never_imports_transformers(fresh: Path) -> None:
    minilm_module.load_minilm()  # makes sure the file exists
    script = textwrap.dedent("""
        import sys
        from lang2ltl2_grounding.core.embeddings import SentenceTransformerEmbedder
        from lang2ltl2_grounding.core.lt.word_vectors import ContextualWordVectors
        vectors = SentenceTransformerEmbedder().embed(["the cafe near the bank"])
        words = ContextualWordVectors(all_layers=True).matrices([["go", "to", "a"]])
        assert vectors.shape == (1, 384) and words[0].shape == (3, 7, 384)
        heavy = sorted(name for name in ("transformers", "sentence_transformers", "sklearn")
                       if name in sys.modules)
        print("HEAVY", heavy)
    """)
    env = dict(os.environ, **{minilm_module.MINILM_CACHE_DIR_ENV: str(fresh)})
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert "HEAVY []" in done.stdout, done.stdout


def test_a_corrupt_compiled_file_is_rebuilt_with_a_warning(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, caplog: pytest.LogCaptureFixture,
) -> None:
    monkeypatch.setattr(minilm_module, "_LOADED", {})
    monkeypatch.setenv(minilm_module.MINILM_CACHE_DIR_ENV, str(tmp_path))
    path = minilm_module.compiled_path(packaged_model_path())
    assert path is not None and path.parent == tmp_path
    path.write_bytes(b"not a TorchScript archive")
    with caplog.at_level(logging.WARNING, logger="lang2ltl2_grounding.minilm"):
        model = minilm_module.load_minilm()
    assert model.compiled
    assert any("does not load" in record.getMessage() for record in caplog.records)
    assert path.stat().st_size > 1_000_000  # rewritten with the real encoder
    monkeypatch.setattr(minilm_module, "_LOADED", {})
    assert minilm_module.load_minilm().compiled  # and the rewritten file loads


def test_caching_off_still_compiles_in_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(minilm_module, "_LOADED", {})
    monkeypatch.setenv(minilm_module.MINILM_CACHE_DIR_ENV, "")
    assert minilm_module.compiled_path(packaged_model_path()) is None
    model = minilm_module.load_minilm()
    assert model.compiled
    assert model.sentence_embeddings(["a bakery"]).shape == (1, 384)
