"""The SRER tagger network: word, shape and hashed character n-gram features into a BiGRU.

Imports torch; :mod:`lang2ltl2_grounding.core.srer.tagger` imports this module only when a
model is loaded or trained, so importing the SRER package stays cheap.
"""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["TaggerNetwork"]


class TaggerNetwork(nn.Module):
    """BIO tagger over tokens.

    Each token is the concatenation of a word embedding (lower-cased word, or UNK), a shape
    embedding (capitalized, lower, digits, punctuation...) and the mean of its hashed character
    2-4-gram embeddings (so unseen landmark names still get a representation); a two-layer
    bidirectional GRU reads the sentence and a linear layer scores the tags O, B, I.
    """

    def __init__(
        self,
        vocabulary_size: int,
        ngram_buckets: int,
        shape_count: int,
        word_dimension: int = 64,
        ngram_dimension: int = 48,
        shape_dimension: int = 8,
        hidden_size: int = 96,
        layers: int = 2,
        dropout: float = 0.25,
        tag_count: int = 3,
    ) -> None:
        super().__init__()
        self.words = nn.Embedding(vocabulary_size, word_dimension, padding_idx=0)
        self.ngrams = nn.Embedding(ngram_buckets + 1, ngram_dimension, padding_idx=0)
        self.shapes = nn.Embedding(shape_count, shape_dimension, padding_idx=0)
        self.dropout = nn.Dropout(dropout)
        self.gru = nn.GRU(
            word_dimension + ngram_dimension + shape_dimension,
            hidden_size,
            num_layers=layers,
            batch_first=True,
            bidirectional=True,
            dropout=dropout if layers > 1 else 0.0,
        )
        self.output = nn.Linear(2 * hidden_size, tag_count)

    def forward(
        self,
        words: torch.Tensor,
        shapes: torch.Tensor,
        ngrams: torch.Tensor,
        lengths: torch.Tensor,
    ) -> torch.Tensor:
        """Return tag scores of shape (batch, time, tags) for padded token features."""
        ngram_vectors = self.ngrams(ngrams)
        counts = (ngrams > 0).sum(dim=-1, keepdim=True).clamp(min=1)
        ngram_mean = ngram_vectors.sum(dim=2) / counts
        features = torch.cat([self.words(words), ngram_mean, self.shapes(shapes)], dim=-1)
        features = self.dropout(features)
        packed = nn.utils.rnn.pack_padded_sequence(
            features, lengths.cpu(), batch_first=True, enforce_sorted=False
        )
        encoded, _ = self.gru(packed)
        unpacked, _ = nn.utils.rnn.pad_packed_sequence(
            encoded, batch_first=True, total_length=words.shape[1]
        )
        scores: torch.Tensor = self.output(self.dropout(unpacked))
        return scores
