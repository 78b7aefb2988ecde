"""Macro operators of the model's prefix notation: fixed Lang2LTL sub-formulas as one token.

The restricted-avoidance patterns ("at least / at most / exactly n times") and the strictness
conjuncts of the strictly ordered visit are long, regular token runs (up to 69 tokens) that a
small recurrent decoder would have to count out. The model emits them as macro operators
instead, still in prefix notation with a fixed arity, and ``expand`` replaces each by its exact
expansion before the formula goes to Spot:

* ``#atleastN x`` (N = 2..5): ``F & x U x & ! x U ! x ... F x`` (N nested visits; N = 1 is ``F x``)
* ``#atmostN x`` (N = 1..5): ``! #atleast(N+1) x``
* ``#exactlyN x`` (N = 1..5): ``M`` (N visits) (N visit/leave alternations)
* ``#strict x y``: ``U ! x U x U ! x y`` (x is visited once before y)

Operands may be any sub-formulas (``expand`` substitutes them), so every output of the
constrained decoder stays exactly one formula. ``compress`` is the inverse used on training
targets (it only forms macros over symbols); ``expand(compress(p)) == p`` always.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

from apmdp_planner.core.ltl import PREFIX_ARITY

__all__ = ["MACRO_ARITY", "TOKEN_ARITY", "compress", "expand", "expansion"]

MAX_COUNT = 5
MACRO_ARITY: dict[str, int] = {
    **{f"#atleast{n}": 1 for n in range(2, MAX_COUNT + 1)},
    **{f"#atmost{n}": 1 for n in range(1, MAX_COUNT + 1)},
    **{f"#exactly{n}": 1 for n in range(1, MAX_COUNT + 1)},
    "#strict": 2,
}
#: Arity of every operator token the model may emit (Spot's prefix operators and the macros).
TOKEN_ARITY: dict[str, int] = {**PREFIX_ARITY, **MACRO_ARITY}


def _at_least(count: int, symbol: str) -> list[str]:
    if count == 1:
        return ["F", symbol]
    return ["F", "&", symbol, "U", symbol, "&", "!", symbol, "U", "!", symbol,
            *_at_least(count - 1, symbol)]


def expansion(macro: str, operands: Sequence[str]) -> list[str]:
    """Return the prefix tokens a macro stands for, over the given operand symbols."""
    if macro == "#strict":
        first, second = operands
        return ["U", "!", first, "U", first, "U", "!", first, second]
    symbol = operands[0]
    if macro.startswith("#atleast"):
        return _at_least(int(macro[len("#atleast"):]), symbol)
    if macro.startswith("#atmost"):
        return ["!", *_at_least(int(macro[len("#atmost"):]) + 1, symbol)]
    if macro.startswith("#exactly"):
        count = int(macro[len("#exactly"):])
        visits = ["&", symbol, "F", "&", "!", symbol, "F"] * (count - 1) + [symbol]
        alternations = ["|", "!", symbol, "G", "|", symbol, "G"] * count + ["!", symbol]
        return ["M", *visits, *alternations]
    raise ValueError(f"unknown macro {macro!r}")


_BY_LENGTH = sorted(MACRO_ARITY, key=lambda m: -len(expansion(m, ["a", "b"][: MACRO_ARITY[m]])))


@lru_cache(maxsize=65_536)
def _compress(tokens: tuple[str, ...]) -> tuple[str, ...]:
    out: list[str] = []
    position = 0
    while position < len(tokens):
        for macro in _BY_LENGTH:
            if macro == "#strict":
                if position + 9 > len(tokens):
                    continue
                operands = [tokens[position + 2], tokens[position + 8]]
            else:
                operands = [next((t for t in tokens[position:] if t not in TOKEN_ARITY), "")]
            if not all(operands) or any(o in TOKEN_ARITY for o in operands):
                continue
            expanded = expansion(macro, operands)
            if list(tokens[position: position + len(expanded)]) == expanded:
                out.extend([macro, *operands])
                position += len(expanded)
                break
        else:
            out.append(tokens[position])
            position += 1
    return tuple(out)


def compress(prefix: Sequence[str]) -> tuple[str, ...]:
    """Replace every macro expansion in a prefix formula by the macro (leftmost, longest)."""
    return _compress(tuple(prefix))


def expand(tokens: Sequence[str]) -> tuple[str, ...]:
    """Replace every macro by its expansion, its operands (any sub-formulas) substituted.

    Raises ValueError when the tokens are not exactly one prefix formula.
    """
    position = 0

    def subtree() -> list[str]:
        nonlocal position
        if position >= len(tokens):
            raise ValueError(f"prefix formula {' '.join(tokens)!r} ends early")
        token = tokens[position]
        position += 1
        arity = TOKEN_ARITY.get(token, 0)
        operands = [subtree() for _ in range(arity)]
        if token not in MACRO_ARITY:
            return [token, *[t for operand in operands for t in operand]]
        placeholders = [f"${index}" for index in range(arity)]
        out: list[str] = []
        for piece in expansion(token, placeholders):
            out.extend(operands[placeholders.index(piece)] if piece in placeholders else [piece])
        return out

    result = subtree()
    if position != len(tokens):
        raise ValueError(f"prefix formula {' '.join(tokens)!r} has extra tokens")
    return tuple(result)
