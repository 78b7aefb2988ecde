"""The trained SRER role tagger: features, decoding, loading with a checksum, saving.

Tags are :data:`~lang2ltl2_grounding.core.srer.roles.ROLE_TAGS` over the tokens of
:func:`~lang2ltl2_grounding.core.srer.text.tokenize`: outside, or the figure / relation /
ground / filler role of a token inside a referring expression, ``B-`` opening a new one.
Decoding is a Viterbi pass over the allowed transitions
(:func:`~lang2ltl2_grounding.core.srer.roles.decode_tags`), so every decoded expression is
well formed.
"""

from __future__ import annotations

import hashlib
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lang2ltl2_grounding.core.errors import ModelFileError
from lang2ltl2_grounding.core.srer.roles import (
    ROLE_TAGS,
    RoleExpression,
    decode_tags,
    expressions_from_tags,
)

__all__ = ["DEFAULT_MODEL_PATH", "SpanTagger", "TAGS", "sha256_of", "token_shape"]

#: The committed model (trained by ``python -m lang2ltl2_eval.srer.train``).
DEFAULT_MODEL_PATH = Path(__file__).resolve().parents[2] / "models" / "srer" / "tagger.pt"

TAGS: tuple[str, ...] = ROLE_TAGS
_PAD, _UNKNOWN = 0, 1
_SHAPES = ("<pad>", "lower", "capitalized", "upper", "digit", "punctuation", "other")
_MAX_NGRAMS = 24


def token_shape(token: str) -> int:
    """Return the shape class of a token (index into the shape embedding)."""
    if any(character.isdigit() for character in token):
        return 4
    if not any(character.isalnum() for character in token):
        return 5
    if token.islower():
        return 1
    if token.isupper() and len(token) > 1:
        return 3
    if token[:1].isupper():
        return 2
    return 6


def _ngrams(token: str, buckets: int) -> list[int]:
    """Return the hashed character 2-, 3- and 4-grams of a token (ids 1..buckets)."""
    text = f"<{token.lower()}>"
    grams = [text[i:i + n] for n in (2, 3, 4) for i in range(len(text) - n + 1)]
    ids = [zlib.crc32(gram.encode("utf-8")) % buckets + 1 for gram in grams]
    return ids[:_MAX_NGRAMS]


def sha256_of(path: Path) -> str:
    """Return the hex SHA-256 of a file."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class SpanTagger:
    """A trained role tagger for referring expressions (module docstring).

    Args:
        network: a :class:`~lang2ltl2_grounding.core.srer.network.TaggerNetwork`.
        vocabulary: lower-cased words; index 0 is padding and 1 unknown.
        config: the network's constructor arguments and the n-gram bucket count.

    """

    def __init__(self, network: Any, vocabulary: Sequence[str], config: dict[str, Any]) -> None:
        self.network = network
        self.vocabulary = list(vocabulary)
        self.word_ids = {word: index for index, word in enumerate(self.vocabulary)}
        self.config = dict(config)
        self.buckets = int(config["ngram_buckets"])

    @classmethod
    def create(cls, vocabulary: Sequence[str], **config: Any) -> SpanTagger:
        """Return a new, untrained tagger over ``vocabulary`` (used by training)."""
        from lang2ltl2_grounding.core.srer.network import TaggerNetwork

        config = {"ngram_buckets": 8192, "tag_count": len(TAGS), **config}
        config["vocabulary_size"] = len(vocabulary)
        config["shape_count"] = len(_SHAPES)
        return cls(TaggerNetwork(**config), vocabulary, config)

    @classmethod
    def load(cls, path: Path = DEFAULT_MODEL_PATH) -> SpanTagger:
        """Load a tagger, first checking the file against its ``.sha256`` companion.

        Raises ModelFileError naming the file and what to do when it is missing, does not
        match its checksum, or cannot be read.
        """
        path = Path(path)
        checksum_path = path.with_name(path.name + ".sha256")
        if not path.is_file():
            raise ModelFileError(
                f"the SRER model file {path} is missing; reinstall the package or retrain it "
                "with 'python -m lang2ltl2_eval.srer.train'"
            )
        if not checksum_path.is_file():
            raise ModelFileError(
                f"the checksum file {checksum_path} is missing; restore it next to {path.name}"
            )
        expected = checksum_path.read_text(encoding="utf-8").split()[0].strip().lower()
        actual = sha256_of(path)
        if actual != expected:
            raise ModelFileError(
                f"the SRER model file {path} does not match its checksum ({actual[:12]}... "
                f"instead of {expected[:12]}...); it is corrupt or was replaced: restore it "
                "or retrain it"
            )
        import torch

        from lang2ltl2_grounding.core.srer.network import TaggerNetwork

        try:
            saved = torch.load(path, map_location="cpu", weights_only=True)
            config = dict(saved["config"])
            if tuple(saved.get("tags", ())) != TAGS:
                raise ValueError(f"its tags are {saved.get('tags')}, this code's {TAGS}")
            network = TaggerNetwork(**config)
            network.load_state_dict(saved["state_dict"])
        except (RuntimeError, KeyError, TypeError, ValueError, OSError) as error:
            raise ModelFileError(
                f"could not read the SRER model {path} ({error}); retrain it with "
                "'python -m lang2ltl2_eval.srer.train'"
            ) from error
        network.eval()
        return cls(network, saved["vocabulary"], config)

    def save(self, path: Path) -> str:
        """Save the tagger and its ``.sha256`` companion; return the checksum."""
        import torch

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = {key: value.detach().clone() for key, value in self.network.state_dict().items()}
        saved = {"config": self.config, "vocabulary": self.vocabulary, "state_dict": state,
                 "tags": list(TAGS)}
        torch.save(saved, path)
        checksum = sha256_of(path)
        path.with_name(path.name + ".sha256").write_text(f"{checksum}  {path.name}\n",
                                                          encoding="utf-8")
        return checksum

    # -- features ----------------------------------------------------------------------------
    def encode(self, sentences: Sequence[Sequence[str]]) -> tuple[Any, Any, Any, Any]:
        """Return padded (words, shapes, ngrams, lengths) tensors for tokenized sentences."""
        import torch

        lengths = [max(1, len(tokens)) for tokens in sentences]
        width = max(lengths) if lengths else 1
        words = np.zeros((len(sentences), width), dtype=np.int64)
        shapes = np.zeros((len(sentences), width), dtype=np.int64)
        ngrams = np.zeros((len(sentences), width, _MAX_NGRAMS), dtype=np.int64)
        for row, tokens in enumerate(sentences):
            for column, token in enumerate(tokens):
                words[row, column] = self.word_ids.get(token.lower(), _UNKNOWN)
                shapes[row, column] = token_shape(token)
                ids = _ngrams(token, self.buckets)
                ngrams[row, column, : len(ids)] = ids
            if not tokens:
                shapes[row, 0] = 5
        return (torch.from_numpy(words), torch.from_numpy(shapes), torch.from_numpy(ngrams),
                torch.tensor(lengths, dtype=torch.int64))

    # -- prediction --------------------------------------------------------------------------
    def predict_tags(self, sentences: Sequence[Sequence[str]],
                     names: Sequence[tuple[np.ndarray, np.ndarray] | None] | None = None
                     ) -> list[list[str]]:
        """Return, for each tokenized sentence, the best allowed tag of each token.

        ``names``: per sentence, the gazetteer's per-token links and name roles
        (``NameGazetteer.constraints``) or None; they keep the map's landmark names whole.
        """
        import torch

        if not sentences:
            return []
        self.network.eval()
        with torch.no_grad():
            scores = torch.log_softmax(self.network(*self.encode(sentences)), dim=-1).numpy()
        constraints = names or [None] * len(sentences)
        tagged = []
        for row, tokens in enumerate(sentences):
            links, name_roles = constraints[row] or (None, None)
            tags = decode_tags(scores[row, : len(tokens)], links, name_roles, tokens)
            tagged.append([TAGS[t] for t in tags])
        return tagged

    def predict_expressions(self, sentences: Sequence[Sequence[str]],
                            names: Sequence[tuple[np.ndarray, np.ndarray] | None] | None = None
                            ) -> list[list[RoleExpression]]:
        """Return, for each tokenized sentence, its referring expressions with their roles."""
        return [expressions_from_tags(tags) for tags in self.predict_tags(sentences, names)]

    def predict_spans(self, sentences: Sequence[Sequence[str]]) -> list[list[tuple[int, int]]]:
        """Return, for each tokenized sentence, its RE spans as (start, end) token ranges."""
        return [[expression.span for expression in found]
                for found in self.predict_expressions(sentences)]
