"""The map's landmark names as a gazetteer for the SRER tagger: a name is never cut in two.

A command over a real map strings proper names together that no training generator has
seen ("... adjacent to the tre the hotel north of the Somsola and Ateneumin
julkisivuveistokset"), and a tagger that reads word by word cuts "Ateneumin julkisivuveistokset"
after its first word, or joins "Kirjatalo" and "Bystro" into one figure. The robot knows the
names on its map, so the decoder may use them:

- the tokens of a name found in the command share one role: a name is never split between two
  expressions or two roles, and none of its words is a relation ("Cafe by the Sea");
- a name that directly follows another name starts a new role run: the figure or the ground
  ends where the next name begins ("Kirjatalo | Bystro in front of ..."); a conjunction
  between two names separates two places ("by Deliberi | and | Pop Pankki": outside every
  expression), unless "between" comes just before the first name (then it joins the two
  grounds); an article right after a name starts a new run ("Wildflour | the Indian
  restaurant"), and a word of a relation phrase right after a name neither goes on the name's
  run nor opens a figure ("Q-Park | alongside Ticketmaster": the relation, or the task's own
  words), as such words are never the end of a name the map knows; and when only relation
  words and articles stand between a figure's name and the next name, they are that figure's
  relation ("Wood | by | North Branch Arts", not "by" of the task);
- a name is a figure or a ground, never relation or filler words ("right of Kulma": Kulma is
  the ground, not part of the relation); and a name of more than one word, or one capitalized
  word past the command's first, is part of an expression, not of the task's own words (a
  name made only of words that relations and modifiers use, such as "Near", is exempt from
  both rules).

Names are matched case-insensitively on the tagger's own tokens, leftmost and longest first.
What the tagger does outside names is unchanged, and a command naming nothing on the map is
decoded exactly as without a gazetteer.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from lang2ltl2_grounding.core.srer.text import tokenize

__all__ = ["AFTER_NAME", "BREAK", "CONTINUE", "FREE", "IN_NAME", "NAMED", "RELATING",
           "SEPARATE", "NameGazetteer"]

#: Per-token links of :meth:`NameGazetteer.links` (what may hold between a token and the one
#: before it): no constraint; the same role run as the previous token (inside a name); a new
#: role run (the first token of a name right after another name); outside every expression
#: (a conjunction between two names); neither the name's run nor a new figure (a relation
#: word right after a name); after a figure, its relation (a relation word between two names).
FREE, CONTINUE, BREAK, SEPARATE, AFTER_NAME, RELATING = 0, 1, 2, 3, 4, 5
#: Per-token roles of :meth:`NameGazetteer.name_roles`: inside a name (figure, ground or
#: outside); inside a name that must be part of an expression (figure or ground).
IN_NAME, NAMED = 1, 2
#: Words that join two places into a list ("X and Y"), and the articles that open a phrase.
_CONJUNCTIONS = frozenset({"and", "or", "&", ","})
_ARTICLES = frozenset({"the", "a", "an"})


def _role_words() -> frozenset[str]:
    """Return the words of relation phrases and relation modifiers."""
    from lang2ltl2_grounding.core.relations import RELATION_PHRASES
    from lang2ltl2_grounding.core.srer.lexicon import READ_RELATION_PHRASES
    from lang2ltl2_grounding.core.srer.roles import MODIFIER_WORDS

    words = set(MODIFIER_WORDS) | {"and", "&"}
    for phrase in (*RELATION_PHRASES, *READ_RELATION_PHRASES):
        words.update(token.text.lower() for token in tokenize(phrase))
    return frozenset(words)


class NameGazetteer:
    """Landmark names, matched on command tokens (module docstring).

    Args:
        names: the map's landmark names; empty or punctuation-only names are skipped.

    """

    def __init__(self, names: Iterable[str]) -> None:
        by_first: dict[str, set[tuple[str, ...]]] = {}
        for name in names:
            words = tuple(token.text.lower() for token in tokenize(str(name)))
            if not words or not any(character.isalnum() for character in "".join(words)):
                continue
            by_first.setdefault(words[0], set()).add(words)
        #: For each first word, the names starting with it, longest first.
        self._by_first = {word: sorted(found, key=len, reverse=True)
                          for word, found in by_first.items()}
        self._role_words = _role_words()
        #: Words that never go on a name's run: relation words, not the conjunctions (a
        #: list of names has its own rule).
        from lang2ltl2_grounding.core.srer.roles import TEMPORAL_WORDS

        self._after_name_words = self._role_words - _CONJUNCTIONS - TEMPORAL_WORDS
        #: What may stand between a figure's name and its ground's name.
        self._between_names_words = self._after_name_words | _ARTICLES
        self.size = sum(len(found) for found in self._by_first.values())

    def matches(self, words: Sequence[str]) -> list[tuple[int, int]]:
        """Return the token ranges (start, end exclusive) of names in ``words``."""
        lowered = [word.lower() for word in words]
        found: list[tuple[int, int]] = []
        position = 0
        while position < len(lowered):
            for name in self._by_first.get(lowered[position], ()):
                end = position + len(name)
                if tuple(lowered[position:end]) == name:
                    found.append((position, end))
                    position = end
                    break
            else:
                position += 1
        return found

    def links(self, words: Sequence[str],
              found: Sequence[tuple[int, int]] | None = None) -> np.ndarray:
        """Return one of FREE / CONTINUE / BREAK per token of ``words``.

        ``found``: :meth:`matches` of ``words``, when the caller has them already.
        """
        links = np.full(len(words), FREE, dtype=np.int8)
        previous_start = previous_end = -1
        names = self.matches(words) if found is None else found
        for start, end in names:
            links[start + 1:end] = CONTINUE
            if start == previous_end and start > 0:
                links[start] = BREAK
            elif (start == previous_end + 1 and previous_end > 0
                  and words[previous_end].lower() in _CONJUNCTIONS):
                before = {word.lower() for word in words[max(0, previous_start - 3):
                                                         previous_start]}
                links[start] = BREAK
                links[previous_end] = BREAK if "between" in before else SEPARATE
            previous_start, previous_end = start, end
        starts = {start for start, _ in names}
        for _, end in names:
            if end < len(words) and links[end] == FREE:
                word = words[end].lower()
                if word in _ARTICLES:
                    links[end] = BREAK
                elif word in self._after_name_words:
                    links[end] = AFTER_NAME
                    following = end
                    while (following < len(words) and following - end < 6
                           and following not in starts
                           and words[following].lower() in self._between_names_words):
                        following += 1
                    if following in starts:
                        links[end] = RELATING
        return links

    def name_roles(self, words: Sequence[str],
                   found: Sequence[tuple[int, int]] | None = None) -> np.ndarray:
        """Return FREE / IN_NAME / NAMED per token of ``words`` (module docstring)."""
        roles = np.full(len(words), FREE, dtype=np.int8)
        for start, end in self.matches(words) if found is None else found:
            if all(word.lower() in self._role_words for word in words[start:end]):
                continue  # "Near", "Behind the Bar"? its words may still be a relation
            single_capitalized = end - start == 1 and start > 0 and words[start][:1].isupper()
            roles[start:end] = NAMED if end - start > 1 or single_capitalized else IN_NAME
        return roles

    def constraints(self, words: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Return :meth:`links` and :meth:`name_roles` of ``words`` (the decoder's inputs)."""
        found = self.matches(words)
        return self.links(words, found), self.name_roles(words, found)
