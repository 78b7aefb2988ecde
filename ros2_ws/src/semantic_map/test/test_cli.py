"""The `map` CLI: build, validate (exit codes and reasons), info --json, render."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import pytest
from semantic_map.cli import main, register


def test_register_adds_map_command(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser(prog="lang2ltl2")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["map", "build", "--city", "city1", "-o", str(tmp_path / "c1")])
    assert args.func(args) == 0
    assert (tmp_path / "c1" / "map.json").is_file()


@pytest.fixture(scope="module")
def city(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("cli") / "city2"
    assert main(["map", "build", "--city", "city2", "-o", str(folder)]) == 0
    return folder


def test_info_json(city: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "info", str(city), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["landmarks"] == 34
    assert summary["connected"] is True
    assert summary["images"] > 0 and summary["waypoints"] > 34 and summary["edges"] > 34


def test_validate(city: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "validate", str(city)]) == 0
    broken = tmp_path / "broken"
    shutil.copytree(city, broken)
    document = json.loads((broken / "map.json").read_text())
    document["edges"][0]["b"] = "nowhere"
    (broken / "map.json").write_text(json.dumps(document))
    capsys.readouterr()
    assert main(["map", "validate", str(broken)]) == 1
    error = capsys.readouterr().err
    assert "edges[0].b" in error and "unknown waypoint 'nowhere'" in error
    assert main(["map", "info", str(broken)]) == 1


def test_render(city: Path, tmp_path: Path) -> None:
    output = tmp_path / "city2.png"
    assert main(["map", "render", str(city), "-o", str(output)]) == 0
    assert output.read_bytes()[:4] == b"\x89PNG" and output.stat().st_size > 10_000


def test_build_osm_with_bbox(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from semantic_map.core.osm_import import bundled_helsinki_extract

    folder = tmp_path / "kamppi"
    assert main(["map", "build", "--osm", str(bundled_helsinki_extract()), "--bbox",
                 "60.165,24.935,60.170,24.945", "-o", str(folder)]) == 0
    assert "OpenStreetMap contributors" in (folder / "ATTRIBUTION.md").read_text()
    capsys.readouterr()
    assert main(["map", "info", str(folder), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["connected"] and summary["landmarks"] > 50


def test_bad_build_arguments(tmp_path: Path) -> None:
    assert main(["map", "build", "--osm", str(tmp_path / "none.pbf"), "-o",
                 str(tmp_path / "x")]) == 1
    with pytest.raises(SystemExit):
        main(["map", "build", "--city", "atlantis", "-o", str(tmp_path / "x")])
