"""What a Table 1 run writes: the JSON summary, Table 1 in docs/results.md, the failure files.

- :func:`summary_json`: per city and overall, each metric's ``{mean, std}`` over seeds (as
  fractions, 0-1), ``n_commands``, the ablation, the hand-written cases apart, the settings and
  the wall time.
- :func:`table1_markdown` / :func:`write_results`: Table 1 as Markdown (cells ``mean ± std`` in
  percent), the paper's row beside ours, written only between ``<!-- table1:start -->`` and
  ``<!-- table1:end -->`` of the results file; everything else in the file stays as it was.
- :func:`write_failure_files` / :func:`read_failures`: one JSONL per city of every failed case:
  the case, the stage that failed first, and what each stage returned.
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from lang2ltl2_eval.spatial.cases import EvalCase, case_from_dict
from lang2ltl2_eval.spatial.metrics import (
    METRICS,
    CaseOutcome,
    mean_std,
    summarize,
    summarize_run,
)

__all__ = [
    "PAPER_SOURCE",
    "PAPER_TABLE1",
    "TABLE1_END",
    "TABLE1_START",
    "ablation_summary",
    "image_object_split",
    "failure_record",
    "read_failures",
    "replace_section",
    "summary_json",
    "table1_markdown",
    "write_failure_files",
    "write_results",
]

TABLE1_START = "<!-- table1:start -->"
TABLE1_END = "<!-- table1:end -->"
#: The paper's Table 1 figures we could source, in percent: only the full system's mean over
#: its four cities, as the issue states it. Every other cell prints "n/a (not in our source)".
PAPER_TABLE1: dict[str, tuple[float, float]] = {"full_system": (93.53, 4.33)}
PAPER_SOURCE = (
    "Liu, Shah, Konidaris, Tellex, Paulius, \"Lang2LTL-2: Grounding Spatiotemporal Navigation "
    "Commands Using Large Language and Vision-Language Models\", Table 1, full-system accuracy "
    "over its four cities, as quoted by issue 22; the offline search tool held no copy of the "
    "paper, so its other cells are not reproduced here")
_COLUMNS: tuple[tuple[str, str], ...] = (
    ("srer", "SRER"), ("reg_top1", "REG top-1"), ("reg_top5", "REG top-5"),
    ("reg_top10", "REG top-10"), ("spg", "SPG"), ("spg_end_to_end", "SPG (from SRER)"),
    ("lt", "LT"), ("full_system", "Full system"))


def _city_means(cities: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Return each metric's mean and std over the cities' means (the paper's "mean" row)."""
    row: dict[str, Any] = {
        metric: mean_std(city[metric]["mean"] for city in cities.values()) for metric in METRICS}
    row["n_commands"] = sum(city["n_commands"] for city in cities.values())
    row["n_cities"] = len(cities)
    return row


def ablation_summary(outcomes: Sequence[CaseOutcome]) -> dict[str, Any]:
    """Return per variant REG top-10 and full-system ``{mean, std}`` over seeds, pooled cities.

    Empty when the run had no ablation. Per city too, under ``cities``.
    """
    variants = list(dict.fromkeys(v for outcome in outcomes for v in outcome.ablation))
    if not variants:
        return {}

    def rates(group: Sequence[CaseOutcome], variant: str) -> dict[str, Any]:
        by_seed: dict[int, list[CaseOutcome]] = {}
        for outcome in group:
            by_seed.setdefault(outcome.seed, []).append(outcome)
        reg, full = [], []
        for seed_group in by_seed.values():
            ranks = [r for o in seed_group for r in o.ablation[variant]["ranks"]]
            reg.append(sum(r is not None and r <= 10 for r in ranks) / len(ranks)
                       if ranks else None)
            full.append(sum(bool(o.ablation[variant]["full_system"]) for o in seed_group)
                        / len(seed_group))
        return {"reg_top10": mean_std(reg), "full_system": mean_std(full)}

    cities = list(dict.fromkeys(outcome.city for outcome in outcomes))
    return {
        "variants": variants,
        "overall": {variant: rates(outcomes, variant) for variant in variants},
        "cities": {city: {variant: rates([o for o in outcomes if o.city == city], variant)
                          for variant in variants} for city in cities},
    }


def summary_json(run: Any) -> dict[str, Any]:
    """Return the JSON summary of an :class:`~lang2ltl2_eval.spatial.harness.EvalRun`."""
    summary = summarize_run(run.outcomes)
    data: dict[str, Any] = {
        "settings": run.settings.as_dict(),
        "wall_time_s": round(run.wall_time_s, 2),
        "timings_s": {name: round(value, 2) for name, value in sorted(run.timings_s.items())},
        "units": "fractions in [0, 1]; std is the population standard deviation over seeds",
        "cities": summary["cities"],
        "overall": summary["overall"],
        "mean_over_cities": _city_means(summary["cities"]) if summary["cities"] else {},
        "first_failure": _failure_counts(run.outcomes),
        "refusals": refusal_counts(run.outcomes),
        "by_image_objects": image_object_split(run.outcomes),
        "ablation": ablation_summary(run.outcomes),
        "paper": {"table1": {metric: {"mean": value[0] / 100, "std": value[1] / 100}
                             for metric, value in PAPER_TABLE1.items()},
                  "source": PAPER_SOURCE},
    }
    if run.settings.handwritten:
        hand = summarize_run(run.handwritten)
        data["handwritten"] = {"note": run.handwritten_note, "cities": hand["cities"],
                               "overall": hand["overall"]}
    return data


def image_object_split(outcomes: Iterable[CaseOutcome]) -> dict[str, Any]:
    """Return the full system's accuracy over commands with and without image-only objects.

    Offline, an image-only object is known by its captions alone (OCR, colour, shape; no
    registry package ships a model that names its category), so the two parts have different
    ceilings. Each part: ``{"n_commands", "full_system": {"mean", "std"}}`` over seeds (all
    maps pooled per seed), ``None`` means when a part is empty.
    """
    listed = list(outcomes)
    parts: dict[str, Any] = {}
    for name, wanted in (("without", False), ("with", True)):
        seeds: dict[int, list[CaseOutcome]] = defaultdict(list)
        for outcome in listed:
            if outcome.image_objects == wanted:
                seeds[outcome.seed].append(outcome)
        summary = summarize(seeds, ("full_system",)) if seeds else {}
        parts[name] = {"n_commands": sum(len(group) for group in seeds.values()),
                       "full_system": summary.get("full_system")}
    return parts


def refusal_counts(outcomes: Iterable[CaseOutcome]) -> dict[str, Any]:
    """Return how many commands the full system refused, overall and per city.

    Every generated command's truth is a task, so each refusal is a false refusal. ``by_part``
    counts the acceptance refusals (``CommandRefusedError``) by the part they name: ``task``,
    ``translation``, ``grounding`` or ``referring expression``, and ``acceptance_right_without``
    those of them the pipeline would have grounded right without the checks (the false
    refusals the checks cost; the others refused a wrong answer); ``by_kind`` every refusal by
    its error class.
    """
    def count(group: list[CaseOutcome]) -> dict[str, Any]:
        refusals = [o.details.get("full_system", {}) for o in group]
        refusals = [r for r in refusals if "refusal" in r]
        by_kind: dict[str, int] = {}
        by_part: dict[str, int] = {}
        right_without = 0
        for refusal in refusals:
            kind = refusal.get("kind", "")
            by_kind[kind] = by_kind.get(kind, 0) + 1
            part = str(refusal.get("weakest_part") or "")
            if kind == "CommandRefusedError":
                name = next((p for p in ("task", "translation", "grounding",
                                         "referring expression") if part.startswith(p)), part)
                by_part[name] = by_part.get(name, 0) + 1
                right_without += bool(refusal.get("right_without_acceptance"))
        return {"n_commands": len(group), "refused": len(refusals),
                "rate": len(refusals) / len(group) if group else None,
                "acceptance": sum(by_part.values()), "acceptance_right_without": right_without,
                "by_part": by_part, "by_kind": by_kind}

    listed = list(outcomes)
    cities = list(dict.fromkeys(o.city for o in listed))
    return {"overall": count(listed),
            "cities": {city: count([o for o in listed if o.city == city]) for city in cities}}


def _failure_counts(outcomes: Iterable[CaseOutcome]) -> dict[str, dict[str, int]]:
    counts: dict[str, dict[str, int]] = {}
    for outcome in outcomes:
        city = counts.setdefault(outcome.city, {})
        stage = outcome.first_failure or "none"
        city[stage] = city.get(stage, 0) + 1
    return counts


def _cell(value: Mapping[str, Any] | None) -> str:
    if not value or value.get("mean") is None:
        return "n/a"
    return f"{100 * value['mean']:.2f} ± {100 * value['std']:.2f}"


def table1_markdown(summary: Mapping[str, Any], command: str, date: str, commit: str) -> str:
    """Return Table 1 (our rows, the paper's row) with the provenance lines under it."""
    header = ["map", *(title for _, title in _COLUMNS), "commands"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]

    def row(name: str, values: Mapping[str, Any]) -> str:
        cells = [_cell(values.get(metric)) for metric, _ in _COLUMNS]
        return "| " + " | ".join([name, *cells, str(values.get("n_commands", ""))]) + " |"

    for city, values in summary["cities"].items():
        lines.append(row(city, values))
    if summary.get("mean_over_cities"):
        lines.append(row("**mean over maps**", summary["mean_over_cities"]))
        lines.append(row("all maps pooled", summary["overall"]))
    paper = ["paper (mean, 4 cities)"]
    for metric, _ in _COLUMNS:
        value = PAPER_TABLE1.get(metric)
        paper.append(f"{value[0]:.2f} ± {value[1]:.2f}" if value else "n/a (not in our source)")
    lines.append("| " + " | ".join([*paper, ""]) + " |")
    settings = summary["settings"]
    seeds = settings.get("seed_values") or list(range(settings["seeds"]))
    notes = [
        "",
        f"Printed by `{command}` on {date} at commit `{commit}`; wall time "
        f"{summary['wall_time_s']:.0f} s.",
        f"Settings: maps {', '.join(settings['cities'])}; seeds {seeds[0]}-{seeds[-1]}; "
        f"cases per map and seed: {settings['limit'] or 'all'}; backend {settings['backend']}"
        f"{' (' + settings['model'] + ')' if settings['backend'] == 'remote' else ''}; "
        f"top-k {settings['top_k']}; SPG spatial search "
        f"{'on' if settings.get('spatial_search', True) else 'off'}; SRER gazetteer "
        f"{'on' if settings.get('gazetteer', True) else 'off'}; "
        f"ablation {'on' if settings['ablation'] else 'off'}.",
        "Cells: accuracy in percent, mean ± population standard deviation over seeds. "
        "\"mean over maps\": mean ± std of the maps' means (the paper's row is of this kind); "
        "\"all maps pooled\": every map's commands of a seed pooled, then over seeds. "
        "SRER: exact predicates and lifted command; REG top-k: per figure and ground phrase; "
        "SPG: true predicates with REG's top 10; SPG (from SRER): SRER's own predicates; "
        "LT: on the true lifted command; full system: the whole pipeline, Spot equivalence, "
        "a refusal is wrong.",
        f"Paper row: {PAPER_SOURCE}.",
    ]
    refusals = summary.get("refusals")
    if refusals and refusals["overall"]["n_commands"]:
        overall = refusals["overall"]
        parts = ", ".join(f"{part} {n}" for part, n in sorted(overall["by_part"].items()))
        notes.append(
            f"Refusals (full system; every command's truth is a task, so each is a false "
            f"refusal): {overall['refused']} of {overall['n_commands']} commands "
            f"({100 * overall['rate']:.2f}%); by the acceptance checks {overall['acceptance']}"
            f"{' (' + parts + ')' if parts else ''}, of which "
            f"{overall['acceptance_right_without']} "
            f"({100 * overall['acceptance_right_without'] / overall['n_commands']:.2f}%) would "
            f"have been grounded right without them; by other errors "
            f"{overall['refused'] - overall['acceptance']}.")
    split = summary.get("by_image_objects")
    if split and split["with"]["n_commands"] and split["without"]["n_commands"]:
        notes.append(
            f"By image-only objects (full system, all maps pooled): commands naming none, "
            f"{split['without']['n_commands']}: {_cell(split['without']['full_system'])}; "
            f"commands naming one as figure or reference, {split['with']['n_commands']}: "
            f"{_cell(split['with']['full_system'])} (offline, such an object is known by its "
            f"captions alone: OCR, colour, shape, no category).")
    ablation = summary.get("ablation")
    if ablation:
        notes += ["", "Landmark-text ablation (REG and the full system re-run per variant, all "
                  "maps pooled; `both` is the system as shipped, `text` / `description` the "
                  "ranker's other text modes, both still with captions; `osm_only`: every "
                  "caption removed; `captions_only`: names and tags removed; "
                  "`drawn_captions`, an upper bound and no offline result: the shipped texts "
                  "plus, for each image-only "
                  "object, the caption a perfect remote captioner would write, from the "
                  "builder's record of what it drew):", "",
                  "| variant | REG top-10 | Full system |", "| --- | --- | --- |"]
        for variant in ablation["variants"]:
            values = ablation["overall"][variant]
            notes.append(f"| {variant} | {_cell(values['reg_top10'])} | "
                         f"{_cell(values['full_system'])} |")
    hand = summary.get("handwritten")
    if hand is not None:
        notes.append("")
        if hand["overall"]["n_commands"]:
            notes.append(f"Hand-written cases, scored apart ({hand['note']}):")
            notes.append("")
            sub = {"cities": hand["cities"], "overall": hand["overall"]}
            hand_lines = table1_rows_only(sub)
            notes.extend(hand_lines)
        else:
            notes.append(f"Hand-written cases: {hand['note']}.")
    return "\n".join(lines + notes) + "\n"


def table1_rows_only(summary: Mapping[str, Any]) -> list[str]:
    """Return a bare Markdown table of per-city rows and the pooled row (hand-written cases)."""
    header = ["map", *(title for _, title in _COLUMNS), "commands"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    rows = [*summary["cities"].items(), ("all pooled", summary["overall"])]
    for name, values in rows:
        cells = [_cell(values.get(metric)) for metric, _ in _COLUMNS]
        lines.append("| " + " | ".join([name, *cells, str(values.get("n_commands", ""))]) + " |")
    return lines


def replace_section(text: str, section: str, start: str = TABLE1_START,
                    end: str = TABLE1_END) -> str:
    """Return ``text`` with what lies between the markers replaced by ``section``.

    Markers that are missing are appended at the end (after a blank line); nothing outside the
    markers changes. ValueError when the end marker comes before the start marker.
    """
    body = section if section.endswith("\n") else section + "\n"
    begin, finish = text.find(start), text.find(end)
    if begin == -1 or finish == -1:
        prefix = text if not text or text.endswith("\n") else text + "\n"
        gap = "\n" if prefix else ""
        return f"{prefix}{gap}{start}\n{body}{end}\n"
    if finish < begin:
        raise ValueError(f"the marker {end!r} comes before {start!r}; fix the results file")
    return f"{text[:begin + len(start)]}\n{body}{text[finish:]}"


def write_results(path: Path, section: str) -> None:
    """Write Table 1 into the results file between the markers (file created with a title)."""
    text = path.read_text(encoding="utf-8") if path.exists() else (
        "# Results\n\nFigures the project's own commands printed; each section says which "
        "command wrote it.\n\n## Table 1: spatiotemporal grounding per stage\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(replace_section(text, section), encoding="utf-8")


def failure_record(case: EvalCase, outcome: CaseOutcome) -> dict[str, Any]:
    """Return a failure-file line: the case, the stage that failed first, each stage's answer."""
    return {
        "case": asdict(case),
        "first_failure": outcome.first_failure,
        "right": {"srer": outcome.srer, "lt": outcome.lt, "reg": outcome.reg,
                  "spg": outcome.spg, "spg_end_to_end": outcome.spg_end_to_end,
                  "full_system": outcome.full_system},
        "stages": outcome.details,
    }


def write_failure_files(out_dir: Path, cases: Sequence[EvalCase],
                        outcomes: Sequence[CaseOutcome], prefix: str = "failures") -> list[Path]:
    """Write ``<prefix>_<city>.jsonl`` of every failed case, one file per city; return them.

    A city without failures gets an empty file, so an old file never stands for a new run.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    by_city: dict[str, list[str]] = {}
    for case, outcome in zip(cases, outcomes, strict=True):
        lines = by_city.setdefault(outcome.city, [])
        if outcome.failed:
            lines.append(json.dumps(failure_record(case, outcome), ensure_ascii=False,
                                    sort_keys=True))
    written = []
    for city, lines in by_city.items():
        path = out_dir / f"{prefix}_{city}.jsonl"
        path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
        written.append(path)
    return written


def read_failures(path: Path) -> list[dict[str, Any]]:
    """Return the lines of a failure file, each ``case`` read back into an EvalCase."""
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if line.strip():
            record = json.loads(line)
            record["case"] = case_from_dict(record["case"], f"{path}:{number}")
            records.append(record)
    return records


def seed_summary(outcomes: Sequence[CaseOutcome]) -> dict[str, Any]:
    """Return :func:`summarize` of outcomes grouped by seed (a convenience for one city)."""
    by_seed: dict[int, list[CaseOutcome]] = {}
    for outcome in outcomes:
        by_seed.setdefault(outcome.seed, []).append(outcome)
    return summarize(by_seed)
