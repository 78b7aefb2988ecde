"""Constrained decoding in prefix notation: the output is always exactly one well-formed formula.

An arity counter tracks how many operands are still open (``need``, 1 at the start): a binary
operator adds one, a unary operator keeps it, a symbol closes one; decoding stops when it reaches
0 (operators are those of ``macros.TOKEN_ARITY``: Spot's prefix operators and the macros). At
every step only tokens that keep the formula completable are allowed:

* symbols: only those of the lifted command;
* every symbol of the command must appear at least once: with ``m`` symbols still missing and
  ``n`` open operands, finishing needs ``n`` more tokens if ``m <= n`` and ``2m - n`` otherwise
  (extra binary operators make room), and that must fit in the steps left before
  ``max_length``; a token is allowed only if the state after it can still finish.

* the operands of a macro operator must be symbols (so its expansion stays linear).

Hence any logits whatsoever give a well-formed formula over exactly the allowed symbols.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch

from lang2ltl2_grounding.core.lt.macros import MACRO_ARITY, TOKEN_ARITY

__all__ = ["DecodedFormula", "DEFAULT_MAX_LENGTH", "can_finish", "greedy_decode", "token_mask"]

#: Upper bound on the length of a decoded prefix formula (the longest in the data is 69 tokens,
#: compositions in training up to 120).
DEFAULT_MAX_LENGTH = 160


@dataclass(frozen=True)
class DecodedFormula:
    """A decoded prefix formula and its mean token probability."""

    tokens: tuple[str, ...]
    confidence: float


def can_finish(need: int, missing: int, remaining: int) -> bool:
    """Whether ``need`` open operands and ``missing`` symbols fit in ``remaining`` steps."""
    if need == 0:
        return missing == 0
    cost = need if missing <= need else 2 * missing - need
    return cost <= remaining


def _feasible(need: int, missing: int, remaining: int, forced: int) -> bool:
    """``can_finish`` when the next ``forced`` tokens must be symbols (macro operands)."""
    if forced:
        if need < forced or remaining < forced:
            return False
        return can_finish(need - forced, max(0, missing - forced), remaining - forced)
    return can_finish(need, missing, remaining)


def token_mask(
    tokens: Sequence[str],
    need: int,
    missing: frozenset[str] | set[str],
    allowed_symbols: frozenset[str] | set[str],
    remaining: int,
    forced: int = 0,
) -> list[bool]:
    """Return, for each target token, whether it may come next.

    ``remaining`` counts the steps left *including* this one; ``forced`` is how many of the
    next tokens must be symbols (the operands of a macro just emitted: macros take symbols
    only, which keeps their expansion linear). Tokens that are neither operators nor allowed
    symbols (padding, BOS, unknown) are never allowed.
    """
    after = remaining - 1
    result = []
    for token in tokens:
        arity = TOKEN_ARITY.get(token)
        if arity is not None:
            operands = arity if token in MACRO_ARITY else 0
            result.append(not forced and _feasible(need + arity - 1, len(missing), after,
                                                   operands))
        elif token in allowed_symbols:
            result.append(_feasible(need - 1, len(missing - {token}), after,
                                    max(0, forced - 1)))
        else:
            result.append(False)
    return result


def greedy_decode(
    step: Callable[[torch.Tensor], torch.Tensor],
    target_tokens: Sequence[str],
    bos_id: int,
    allowed_symbols: Sequence[frozenset[str]],
    max_length: int = DEFAULT_MAX_LENGTH,
) -> list[DecodedFormula]:
    """Greedy constrained decoding of a batch.

    ``step`` maps the previous token ids (batch,) to next-token logits (batch, vocabulary) and
    keeps its own recurrent state; it is called once per step for the whole batch (finished
    rows are fed their last token and ignored). ``allowed_symbols[i]`` are the symbols row i
    may (and must) use; each must be non-empty. Confidence is the mean of the unconstrained
    softmax probability of the chosen tokens.
    """
    batch = len(allowed_symbols)
    for row, symbols in enumerate(allowed_symbols):
        if not symbols:
            raise ValueError(f"row {row}: a formula needs at least one allowed symbol")
        if not can_finish(1, len(symbols), max_length):
            raise ValueError(f"row {row}: {len(symbols)} symbols cannot fit in {max_length}")
    need = [1] * batch
    forced = [0] * batch
    missing = [set(symbols) for symbols in allowed_symbols]
    outputs: list[list[str]] = [[] for _ in range(batch)]
    probabilities: list[list[float]] = [[] for _ in range(batch)]
    previous = torch.full((batch,), bos_id, dtype=torch.long)
    mask_cache: dict[tuple[int, frozenset[str], frozenset[str], int, int], torch.Tensor] = {}
    for position in range(max_length):
        active = [row for row in range(batch) if need[row] > 0]
        if not active:
            break
        logits = step(previous)
        probs = torch.softmax(logits.float(), dim=-1)
        masks = []
        for row in range(batch):
            # Far from the length limit the budget cannot matter: cap it so the cache hits.
            budget = min(max_length - position, need[row] + 2 * len(missing[row]) + 4)
            key = (need[row], frozenset(missing[row]), allowed_symbols[row], budget, forced[row])
            mask = mask_cache.get(key)
            if mask is None:
                mask = torch.tensor(token_mask(target_tokens, *key))
                mask_cache[key] = mask
            masks.append(mask)
        masked = logits.masked_fill(~torch.stack(masks), float("-inf"))
        chosen = masked.argmax(dim=-1)
        next_previous = previous.clone()
        for row in active:
            token_id = int(chosen[row])
            token = target_tokens[token_id]
            outputs[row].append(token)
            probabilities[row].append(float(probs[row, token_id]))
            need[row] += TOKEN_ARITY.get(token, 0) - 1
            if token in MACRO_ARITY:
                forced[row] = MACRO_ARITY[token]
            elif forced[row]:
                forced[row] -= 1
            missing[row].discard(token)
            next_previous[row] = token_id
        previous = next_previous
    return [
        DecodedFormula(tuple(tokens), sum(probs_) / len(probs_))
        for tokens, probs_ in zip(outputs, probabilities, strict=True)
    ]
