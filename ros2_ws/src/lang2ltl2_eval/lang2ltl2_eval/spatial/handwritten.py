"""Hand-written spatial commands: the listing an author gets, the checker, the conversion.

The spec the authors write from is ``docs/spatial_prompts/handwritten_commands.md``; their
files go to ``data/handwritten/`` (one JSONL per author and map). One object a line::

    {"id": "ann-city2-001", "author": "ann", "city": "city2",
     "command": "Go to the cafe north of the bank, then never pass the red car.",
     "formula": "F starbucks & G !red_car",
     "expressions": [
       {"text": "the cafe north of the bank", "landmark": "starbucks",
        "figure": "the cafe", "relation": "north of",
        "grounds": [{"text": "the bank", "landmark": "chase_bank"}]},
       {"text": "the red car", "landmark": "red_car"}]}

``python -m lang2ltl2_eval.spatial.handwritten --map-listing CITY`` prints what an author gets;
``--check FILE --city CITY`` reports every problem of a file (it fixes nothing; exit 1 when
there is one). ``load_handwritten`` turns a checked file into ``cases.EvalCase`` objects
(lifted by replacing each expression's text with a symbol, in order of first mention; a later
mention of a described place by its figure alone, "the kiosk" or "that kiosk" after "the kiosk
east of the bank", is that place's symbol too, when no other expression has that figure:
:func:`lift_truth`).

The relation an author writes in their own words is read with ``phrasing.RELATION_PHRASINGS``
(and the canonical names); one it does not know is reported as unchecked, not as wrong. Truth
is ``geometry``'s, with the robot at the map's first waypoint, as for generated cases.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path
from typing import Any

from lang2ltl2_eval.spatial import geometry
from lang2ltl2_eval.spatial.cases import EvalCase, ExpressionTruth
from lang2ltl2_eval.spatial.generate import MapIndex, build_map, map_index
from lang2ltl2_eval.spatial.phrasing import RELATION_PHRASINGS, category_phrases

__all__ = [
    "HANDWRITTEN_DIR",
    "check_file",
    "check_record",
    "listing",
    "load_handwritten",
    "main",
    "relation_of",
]

#: Where the authors' files are kept.
HANDWRITTEN_DIR = Path(__file__).resolve().parent / "data" / "handwritten"
_REQUIRED = ("id", "author", "city", "command", "formula", "expressions")
_KNOWN = {*_REQUIRED, "pattern", "notes"}
_LIFT_SYMBOLS = ("a", "b", "c", "d", "h")
_PHRASE_TO_RELATION = {phrase: relation for relation, phrases in RELATION_PHRASINGS.items()
                       for phrase in (relation, *phrases)}


def relation_of(words: str) -> str | None:
    """Return the canonical relation of an author's relation words, or None if unknown."""
    return _PHRASE_TO_RELATION.get(re.sub(r"\s+", " ", words.strip().lower()))


def listing(semantic_map, index: MapIndex | None = None) -> str:
    """Return the plain-text listing of a map that an author writes from."""
    index = index or map_index(semantic_map)
    heading = {0.0: "east (+x)"}.get(round(index.robot_yaw, 6),
                                     f"{index.robot_yaw:.3f} rad from east")
    lines = [
        f"map {semantic_map.name}: {len(index.ids)} landmarks; x east, y north, metres",
        f"robot start: ({index.robot_xy[0]:.1f}, {index.robot_xy[1]:.1f}), facing {heading}",
        "left/right/in front of/behind/opposite are as seen from the robot's start, looking at "
        "the reference landmark; every landmark you describe lies within 50 m of its reference",
        "",
        f"{'id':32s} {'x':>8s} {'y':>8s}  name | categories | what its image shows",
    ]
    for landmark in index.landmarks:
        categories = ", ".join(category_phrases(landmark.tags)[0]) or "-"
        shows = ""
        drawn = index.drawn.get(landmark.id)
        if drawn is not None:  # what the builder drew (its record), not the system's captions
            words = (drawn["colour"], drawn["object"].replace("_", " "))
            shows = " | image: " + " ".join(word for word in words if word)
        lines.append(f"{landmark.id:32s} {landmark.x:8.1f} {landmark.y:8.1f}  "
                     f"{landmark.name or '(no name)'} | {categories}{shows}")
    return "\n".join(lines)


def _check_expression(index: MapIndex, expression: Any, command: str,
                      where: str) -> tuple[list[str], list[str]]:
    """Return (problems, notes) of one expression."""
    problems: list[str] = []
    notes: list[str] = []
    if not isinstance(expression, dict):
        return [f"{where}: must be an object"], notes
    text, landmark = expression.get("text"), expression.get("landmark")
    if not isinstance(text, str) or not text.strip():
        return [f"{where}: 'text' must be a non-empty string"], notes
    if text.lower() not in command.lower():
        problems.append(f"{where}: text {text!r} is not in the command")
    if landmark not in index.position:
        return problems + [f"{where}: landmark {landmark!r} is not an id of the map"], notes
    figure = index.position[landmark]
    words = expression.get("relation", "")
    if not words:
        denoted = index.denotation(text)
        if denoted and denoted != {figure}:
            others = sorted(index.ids[i] for i in denoted if i != figure)[:5]
            problems.append(f"{where}: {text!r} could also be {others}; it must name one place")
        elif not denoted:
            notes.append(f"{where}: {text!r} is not in our vocabulary; uniqueness not checked")
        return problems, notes
    relation = relation_of(words)
    grounds = expression.get("grounds", [])
    if not isinstance(grounds, list) or not grounds:
        return problems + [f"{where}: a relation needs 'grounds': [{{text, landmark}}]"], notes
    ground_ids = []
    for number, ground in enumerate(grounds):
        if not isinstance(ground, dict) or ground.get("landmark") not in index.position:
            problems.append(f"{where} ground {number}: needs 'text' and a 'landmark' id of the "
                            "map")
            continue
        ground_ids.append(index.position[ground["landmark"]])
        denoted = index.denotation(str(ground.get("text", "")))
        if str(ground.get("text", "")).lower() not in text.lower():
            problems.append(f"{where} ground {number}: {ground.get('text')!r} is not in the "
                            "expression's text")
        if denoted and denoted != {ground_ids[-1]}:
            problems.append(f"{where} ground {number}: {ground.get('text')!r} names "
                            f"{len(denoted)} landmarks; a reference must name one")
    if problems:
        return problems, notes
    if relation is None:
        notes.append(f"{where}: relation {words!r} is not one of the 19 by our table; its "
                     "truth is not checked")
        return problems, notes
    if len(ground_ids) != geometry.grounds_needed(relation):
        return [f"{where}: {relation!r} takes {geometry.grounds_needed(relation)} ground(s), "
                f"got {len(ground_ids)}"], notes
    verdict = index.classify(relation, figure, ground_ids)
    if verdict == geometry.CLEARLY_FALSE:
        problems.append(f"{where}: {landmark} is not {relation} the reference(s) (seen from "
                        f"the robot's start for left/right/front/behind/opposite)")
        return problems, notes
    if verdict == geometry.BORDERLINE:
        notes.append(f"{where}: {landmark} is {relation} the reference only just (within "
                     f"{geometry.ANGLE_MARGIN_DEG:g} degrees of a border or 10% of 50 m)")
    figure_phrase = str(expression.get("figure", ""))
    candidates = index.denotation(figure_phrase) if figure_phrase else set()
    if not candidates:
        notes.append(f"{where}: figure {figure_phrase!r} is not in our vocabulary; checked "
                     "against every landmark sharing a category with the intended one")
        kinds = set(category_phrases(index.landmarks[figure].tags)[0])
        candidates = {i for i, lm in enumerate(index.landmarks)
                      if kinds & set(category_phrases(lm.tags)[0])} | {figure}
    answers = [i for i in sorted(candidates) if i not in ground_ids and geometry.satisfies(
        relation, index.points[i], [index.points[g] for g in ground_ids], index.robot_xy)]
    if answers != [figure]:
        problems.append(f"{where}: the answers of {text!r} are "
                        f"{[index.ids[i] for i in answers]}, not {landmark} alone")
    return problems, notes


def check_record(index: MapIndex, data: Any, city: str,
                 where: str = "record") -> tuple[list[str], list[str]]:
    """Return (problems, notes) of one hand-written record against the map of ``index``."""
    from lang2ltl2_ltl.errors import FormulaError
    from lang2ltl2_ltl.spot_adapter import atomic_propositions

    if not isinstance(data, dict):
        return [f"{where}: not a JSON object"], []
    problems = [f"{where}: missing field {name!r}" for name in _REQUIRED if name not in data]
    notes = [f"{where}: unknown field {name!r} (ignored)" for name in sorted(set(data) - _KNOWN)]
    if problems:
        return problems, notes
    if data["city"] != city:
        problems.append(f"{where}: city {data['city']!r}, checked against {city!r}")
    command = data["command"]
    if not isinstance(command, str) or not command.strip():
        return problems + [f"{where}: 'command' must be a non-empty string"], notes
    expressions = data["expressions"]
    if not isinstance(expressions, list) or not 1 <= len(expressions) <= 5:
        return problems + [f"{where}: 'expressions' must list 1 to 5 expressions"], notes
    landmarks = []
    for number, expression in enumerate(expressions):
        found, said = _check_expression(index, expression, command,
                                        f"{where} expression {number}")
        problems += found
        notes += said
        if isinstance(expression, dict):
            landmarks.append(expression.get("landmark"))
    if len(set(landmarks)) != len(landmarks):
        problems.append(f"{where}: two expressions mean the same landmark: {landmarks}")
    try:
        named = set(atomic_propositions(str(data["formula"])))
    except FormulaError as error:
        return problems + [f"{where}: formula does not parse: {error}"], notes
    if named != set(landmarks):
        problems.append(f"{where}: the formula names {sorted(named)}, the expressions "
                        f"{sorted(map(str, landmarks))}; they must be the same ids")
    return problems, notes


def _records(path: Path) -> list[tuple[str, Any]]:
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("//"):
            continue
        where = f"{path}:{number}"
        try:
            records.append((where, json.loads(line)))
        except json.JSONDecodeError as error:
            records.append((where, f"not JSON ({error.msg} at column {error.colno})"))
    return records


def check_file(path: Path | str, semantic_map, city: str) -> tuple[list[str], list[str]]:
    """Return (problems, notes) of every record of a hand-written JSONL file."""
    index = map_index(semantic_map)
    problems: list[str] = []
    notes: list[str] = []
    ids: set[str] = set()
    for where, data in _records(Path(path)):
        if isinstance(data, str):
            problems.append(f"{where}: {data}")
            continue
        found, said = check_record(index, data, city, where)
        problems += found
        notes += said
        if isinstance(data, dict) and data.get("id") in ids:
            problems.append(f"{where}: id {data.get('id')!r} repeats")
        if isinstance(data, dict):
            ids.add(str(data.get("id")))
    return problems, notes


def _figure_words(figure: str) -> str:
    words = " ".join(figure.lower().split())
    return re.sub(r"^(the|a|an|that|this)\s+", "", words)


def lift_truth(command: str, items: list[dict[str, Any]], symbol_of: dict[str, str]) -> str:
    """Return the truth's lifted command: every mention of a place replaced by its symbol.

    Each expression's text is replaced (longest first); then a later mention of a relational
    expression's figure with "the", "that" or "this" ("come back to the kiosk" after "the
    kiosk east of the bank") when exactly one expression has that figure. The formula names
    the place at every mention, so the lifted command must too: before, such a mention kept
    its words, and the truth's own lifted command could not be translated to its formula.
    """
    taken: list[tuple[int, int, str]] = []  # (start, end, symbol), never overlapping

    def take(match: re.Match[str], symbol: str) -> None:
        if not any(s < match.end() and match.start() < e for s, e, _ in taken):
            taken.append((match.start(), match.end(), symbol))

    for item in sorted(items, key=lambda e: -len(e["text"])):
        for match in re.finditer(re.escape(item["text"]), command, flags=re.IGNORECASE):
            take(match, symbol_of[item["landmark"]])
    figures = [_figure_words(str(item.get("figure", ""))) for item in items
               if item.get("relation") and item.get("figure")]
    for item in items:
        figure = _figure_words(str(item.get("figure", "")))
        if not item.get("relation") or not figure or figures.count(figure) != 1:
            continue
        symbol = symbol_of[item["landmark"]]
        first_end = min((e for _, e, sym in taken if sym == symbol), default=None)
        if first_end is None:
            continue
        mention = re.compile(rf"\b(?:the same|the|that|this)\s+{re.escape(figure)}\b",
                             re.IGNORECASE)
        for match in mention.finditer(command, first_end):
            take(match, symbol)
    lifted = command
    for start, end, symbol in sorted(taken, reverse=True):
        lifted = lifted[:start] + symbol + lifted[end:]
    return lifted


def load_handwritten(path: Path | str, semantic_map, city: str) -> list[EvalCase]:
    """Return the records of a checked file as cases; raise ValueError if it has problems."""
    from lang2ltl2_ltl.spot_adapter import rename_propositions

    problems, _ = check_file(path, semantic_map, city)
    if problems:
        raise ValueError(f"{path}: {len(problems)} problem(s), first: {problems[0]}; run "
                         f"--check {path} --city {city}")
    index = map_index(semantic_map)
    cases = []
    for _, data in _records(Path(path)):
        items = sorted(data["expressions"],
                       key=lambda e: data["command"].lower().find(e["text"].lower()))
        symbol_of = {e["landmark"]: _LIFT_SYMBOLS[i] for i, e in enumerate(items)}
        lifted = lift_truth(data["command"], items, symbol_of)
        truths = []
        for item in items:
            relation = relation_of(item.get("relation", "")) or ""
            grounds = item.get("grounds", []) if relation else []
            ground_phrases = [str(g["text"]) for g in grounds]
            truths.append(ExpressionTruth(
                symbol=symbol_of[item["landmark"]], text=item["text"], relation=relation,
                figure=str(item.get("figure", item["text"] if not relation else "")),
                grounds=tuple(ground_phrases),
                figure_landmark=item["landmark"],
                ground_landmarks=tuple(str(g["landmark"]) for g in grounds),
                modality=_modality(index, item["landmark"], item.get("figure", item["text"])),
                ground_modalities=tuple(_modality(index, g["landmark"], g["text"])
                                        for g in grounds)))
        cases.append(EvalCase(
            id=str(data["id"]), city=city, seed=-1, source="handwritten",
            pattern=str(data.get("pattern", "handwritten")), command=data["command"],
            lifted_command=lifted, lifted_ltl=rename_propositions(data["formula"], symbol_of),
            expressions=tuple(truths), ltl=data["formula"], robot_xy=index.robot_xy,
            meta={"author": data["author"], "notes": data.get("notes", ""),
                  "relation_words": {symbol_of[e["landmark"]]: e.get("relation", "")
                                     for e in items}}))
    return cases


def _modality(index: MapIndex, landmark_id: str, phrase: str) -> str:
    """Return how ``phrase`` names the landmark: by its name, a category, or its image."""
    landmark = index.landmarks[index.position[landmark_id]]
    for description in index.describing[index.position[landmark_id]]:
        if description.phrase == re.sub(r"^the ", "", phrase.strip().lower()):
            return description.modality
    return "image" if landmark_id in index.drawn else ("name" if landmark.name
                                                      and landmark.name.lower() in
                                                      phrase.lower() else "tag")


def main(argv: list[str] | None = None) -> int:
    """``python -m lang2ltl2_eval.spatial.handwritten``: print a listing, or check a file."""
    parser = argparse.ArgumentParser(prog="python -m lang2ltl2_eval.spatial.handwritten",
                                     description=__doc__.splitlines()[0])
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--map-listing", metavar="CITY", help="print the map an author gets")
    action.add_argument("--check", type=Path, metavar="FILE", help="check a JSONL file")
    parser.add_argument("--city", help="the map a --check file is written for")
    args = parser.parse_args(argv)
    city = args.map_listing or args.city
    if not city:
        parser.error("--check needs --city")
    with tempfile.TemporaryDirectory() as folder:
        semantic_map = build_map(city, Path(folder) / city)
    if args.map_listing:
        print(listing(semantic_map))
        return 0
    problems, notes = check_file(args.check, semantic_map, city)
    for line in problems:
        print(f"problem: {line}")
    for line in notes:
        print(f"note: {line}")
    records = len(_records(args.check))
    print(f"{args.check}: {records} record(s), {len(problems)} problem(s), {len(notes)} note(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
