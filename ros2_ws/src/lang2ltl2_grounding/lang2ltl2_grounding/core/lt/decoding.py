"""Constrained decoding in prefix notation: the output is always exactly one well-formed formula.

The decoder keeps a stack of open operand slots (one at the start). Emitting an operator of
arity k (``macros.TOKEN_ARITY``: Spot's prefix operators and the macros) fills the top slot and
opens k new ones; a symbol fills one; decoding stops when no slot is open. Slots have kinds:

* ``any``: any operator or allowed symbol (a chain macro only when two symbols are allowed);
* ``symbol``: an allowed symbol (the operand of a counted macro);
* ``link``: the first operand of a chain macro: an allowed symbol not yet in the chain;
* ``rest``: a chain's second operand: an allowed symbol not yet in the chain (ending it), or
  the same chain macro again (only while two unused symbols are left).

So every macro expands (its operands are symbols, a chain's symbols distinct). On top of the
grammar: only the command's symbols, and every one of them at least once: with ``m`` symbols
still missing and ``n`` open slots, finishing needs ``n`` more tokens if ``m <= n`` and
``2m - n`` otherwise (a binary operator or a chain link makes room, if some slot can grow),
and that must fit in the steps left before ``max_length``; a token is allowed only if the
state after it can still finish. Hence any logits whatsoever give a well-formed formula over
exactly the allowed symbols.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import torch

from lang2ltl2_grounding.core.lt.macros import CHAIN_MACROS, COUNT_MACROS, TOKEN_ARITY

__all__ = [
    "ANY",
    "DEFAULT_MAX_LENGTH",
    "DecodedFormula",
    "Slot",
    "StepFunction",
    "advance",
    "beam_decode",
    "can_finish",
    "greedy_decode",
    "token_mask",
]

#: Upper bound on the length of a decoded prefix formula in macro form (the longest dataset
#: formula is 9 tokens; compositions in training about 20).
DEFAULT_MAX_LENGTH = 64

#: A slot: ("any",), ("symbol",), ("link", macro, used symbols) or ("rest", macro, used).
Slot = tuple
ANY: Slot = ("any",)
_SYMBOL: Slot = ("symbol",)


@dataclass(frozen=True)
class DecodedFormula:
    """A decoded prefix formula (macro form) and its mean token probability."""

    tokens: tuple[str, ...]
    confidence: float


def can_finish(need: int, missing: int, remaining: int, can_grow: bool = True) -> bool:
    """Whether ``need`` open slots and ``missing`` symbols fit in ``remaining`` steps."""
    if need == 0:
        return missing == 0
    if missing <= need:
        return need <= remaining
    return can_grow and 2 * missing - need <= remaining


def _unused(slot: Slot, allowed: frozenset[str]) -> frozenset[str]:
    return allowed - slot[2] if slot[0] in ("link", "rest") else allowed


def _grows(slot: Slot, allowed: frozenset[str]) -> bool:
    if slot[0] == "any":
        return True
    return slot[0] == "rest" and len(allowed - slot[2]) >= 2


def advance(stack: tuple[Slot, ...], token: str) -> tuple[Slot, ...]:
    """Return the slot stack (top last) after ``token`` fills the top slot."""
    top, rest = stack[-1], stack[:-1]
    if token in CHAIN_MACROS:
        used = top[2] if top[0] == "rest" else frozenset()
        return (*rest, ("rest", token, used), ("link", token, used))
    if token in COUNT_MACROS:
        return (*rest, _SYMBOL)
    arity = TOKEN_ARITY.get(token)
    if arity is not None:
        return (*rest, *([ANY] * arity))
    if top[0] == "link" and rest and rest[-1][0] == "rest":
        chain = rest[-1]
        return (*rest[:-1], ("rest", chain[1], chain[2] | {token}))
    return rest


def _fits(stack: tuple[Slot, ...], missing: int, remaining: int,
          allowed: frozenset[str]) -> bool:
    return can_finish(len(stack), missing, remaining,
                      any(_grows(slot, allowed) for slot in stack))


def token_mask(
    tokens: Sequence[str],
    stack: tuple[Slot, ...],
    missing: frozenset[str] | set[str],
    allowed_symbols: frozenset[str],
    remaining: int,
) -> list[bool]:
    """Return, for each target token, whether it may come next.

    ``stack`` holds the open slots (top last, non-empty); ``remaining`` counts the steps left
    *including* this one. Tokens that are neither operators nor allowed symbols (padding, BOS,
    unknown) are never allowed.
    """
    top = stack[-1]
    kind = top[0]
    unused = _unused(top, allowed_symbols)
    after = remaining - 1
    result = []
    for token in tokens:
        if token in TOKEN_ARITY:
            if kind == "any":
                ok = token not in CHAIN_MACROS or len(allowed_symbols) >= 2
            else:  # only a chain's second operand may continue the chain
                ok = kind == "rest" and token == top[1] and len(unused) >= 2
            missing_after = len(missing)
        else:
            ok = token in unused
            missing_after = len(missing - {token})
        result.append(ok and _fits(advance(stack, token), missing_after, after, allowed_symbols))
    return result


class StepFunction(Protocol):
    """One decoder step over a batch of rows, keeping its own recurrent state."""

    def __call__(self, previous: torch.Tensor) -> torch.Tensor:
        """Map the previous token ids (rows,) to next-token logits (rows, vocabulary)."""

    def select(self, rows: torch.Tensor) -> None:
        """Keep (and reorder, repeat) the state of the given rows (beam search)."""


def greedy_decode(
    step: Callable[[torch.Tensor], torch.Tensor],
    target_tokens: Sequence[str],
    bos_id: int,
    allowed_symbols: Sequence[frozenset[str]],
    max_length: int = DEFAULT_MAX_LENGTH,
) -> list[DecodedFormula]:
    """Greedy constrained decoding of a batch (``beam_decode`` with one beam).

    ``step`` maps the previous token ids (batch,) to next-token logits (batch, vocabulary) and
    keeps its own recurrent state; it is called once per step for the whole batch (finished
    rows are fed padding and ignored). ``allowed_symbols[i]`` are the symbols row i may (and
    must) use; each must be non-empty. Confidence is the mean of the unconstrained softmax
    probability of the chosen tokens.
    """
    return beam_decode(step, target_tokens, bos_id, allowed_symbols, 1, max_length)


def beam_decode(
    step: StepFunction | Callable[[torch.Tensor], torch.Tensor],
    target_tokens: Sequence[str],
    bos_id: int,
    allowed_symbols: Sequence[frozenset[str]],
    beam_size: int,
    max_length: int = DEFAULT_MAX_LENGTH,
) -> list[DecodedFormula]:
    """Constrained beam search: per command the finished formula of highest log-probability.

    ``step`` works on ``len(allowed_symbols) * beam_size`` rows, command i's beams being rows
    ``i * beam_size`` to ``(i + 1) * beam_size - 1`` (for ``beam_size`` > 1 it must offer
    ``select``, called with the surviving rows after every step). Every hypothesis obeys the
    grammar of ``token_mask``, so the result is well-formed for any logits; confidence as in
    ``greedy_decode``. Token 0 (padding) is never allowed; a finished beam is continued with
    it at no cost, so finished and open hypotheses compete on their summed log-probability.
    """
    batch = len(allowed_symbols)
    width = beam_size
    if width < 1:
        raise ValueError(f"beam_size must be at least 1, not {beam_size}")
    for row, symbols in enumerate(allowed_symbols):
        if not symbols:
            raise ValueError(f"row {row}: a formula needs at least one allowed symbol")
        if not can_finish(1, len(symbols), max_length):
            raise ValueError(f"row {row}: {len(symbols)} symbols cannot fit in {max_length}")
    rows = batch * width
    vocabulary = len(target_tokens)
    stacks: list[tuple[Slot, ...]] = [(ANY,)] * rows
    missing = [frozenset(allowed_symbols[r // width]) for r in range(rows)]
    outputs: list[tuple[str, ...]] = [()] * rows
    probability_sums = [0.0] * rows
    scores = torch.full((batch, width), float("-inf"))
    scores[:, 0] = 0.0  # all beams start equal: keep one, or the first step picks duplicates
    previous = torch.full((rows,), bos_id, dtype=torch.long)
    mask_cache: dict[tuple[object, ...], torch.Tensor] = {}
    finished_mask = torch.full((vocabulary,), float("-inf"))
    finished_mask[0] = 0.0
    for position in range(max_length):
        if not any(stacks):
            break
        log_probs = torch.log_softmax(step(previous).float(), dim=-1)
        penalties = []
        for row in range(rows):
            if not stacks[row]:
                penalties.append(finished_mask)
                continue
            # Far from the length limit the budget cannot matter: cap it so the cache hits.
            budget = min(max_length - position, len(stacks[row]) + 2 * len(missing[row]) + 4)
            key = (stacks[row], missing[row], allowed_symbols[row // width], budget)
            penalty = mask_cache.get(key)
            if penalty is None:
                allowed = torch.tensor(token_mask(target_tokens, *key))
                penalty = torch.zeros(vocabulary).masked_fill(~allowed, float("-inf"))
                mask_cache[key] = penalty
            penalties.append(penalty)
        penalty_matrix = torch.stack(penalties)
        open_rows = torch.tensor([bool(stack) for stack in stacks])
        candidates = log_probs.masked_fill(~open_rows.unsqueeze(1), 0.0) + penalty_matrix
        totals = (scores.reshape(rows, 1) + candidates).reshape(batch, width * vocabulary)
        scores, flat = totals.topk(width, dim=-1)
        origins = (flat // vocabulary) + torch.arange(batch).unsqueeze(1) * width
        origin_list = origins.reshape(-1).tolist()
        chosen = (flat % vocabulary).reshape(-1).tolist()
        live = torch.isfinite(scores).reshape(-1).tolist()
        next_stacks, next_missing, next_outputs, next_sums = [], [], [], []
        for row, (origin, token_id) in enumerate(zip(origin_list, chosen, strict=True)):
            stack = stacks[origin]
            if not live[row] or not stack:  # a dead slot, or a finished beam carried on
                next_stacks.append(() if not live[row] else stack)
                next_missing.append(missing[origin])
                next_outputs.append(outputs[origin])
                next_sums.append(probability_sums[origin])
                chosen[row] = 0
                continue
            token = target_tokens[token_id]
            next_stacks.append(advance(stack, token))
            next_missing.append(missing[origin] - {token})
            next_outputs.append((*outputs[origin], token))
            next_sums.append(probability_sums[origin] + float(log_probs[origin, token_id].exp()))
        stacks, missing, outputs, probability_sums = (
            next_stacks, next_missing, next_outputs, next_sums)
        if width > 1:
            step.select(origins.reshape(-1))  # type: ignore[union-attr]
        previous = torch.tensor(chosen, dtype=torch.long)
    best = scores.argmax(dim=-1).tolist()
    results = []
    for command, beam in enumerate(best):
        row = command * width + beam
        results.append(DecodedFormula(outputs[row], probability_sums[row] / len(outputs[row])))
    return results
