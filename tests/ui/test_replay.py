"""Replays (``export --html``), thumbnails and the gallery, without a browser."""

from __future__ import annotations

import base64
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.export.thumbnail import thumbnail_svg
from sandbox.scenario.catalog import scenario_files
from sandbox.session import commands as c
from sandbox.session.loader import load
from sandbox.session.state import SessionState
from sandbox.ui.gallery import build_gallery, figure_of, look_for, markdown_inline
from sandbox.ui.replay import MAX_PLAYBACK, ReplayOptions, playback_speed, record_replay
from sandbox.ui.replay_button import replay_request

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
EMBED = re.compile(r'window\.__VISER_EMBED_DATA__="([A-Za-z0-9+/=]+)"')


def test_playback_speed_is_real_time_up_to_a_minute_then_a_round_factor() -> None:
    assert playback_speed(40.0, None) == 1.0
    assert playback_speed(MAX_PLAYBACK, None) == 1.0
    assert playback_speed(90.0, None) == 2.0
    assert playback_speed(400.0, None) == 10.0
    assert playback_speed(2100.0, None) == 50.0
    assert playback_speed(90.0, 3.0) == 3.0
    with pytest.raises(ValueError):
        playback_speed(10.0, 0.0)


def test_a_replay_embeds_the_recording_in_one_html_file() -> None:
    loaded = load(SCENARIOS / "ch2_escape_2d.json")
    replay = record_replay(loaded, ReplayOptions(duration=2.0, fps=10.0))
    assert replay.frames == 21  # t = 0, 0.1, ..., 2.0
    assert replay.sim_time == pytest.approx(2.0)
    assert replay.speed == 1.0 and replay.playback == pytest.approx(2.0)
    assert len(replay.trails) == 3 and all(len(t) > 5 for t in replay.trails)
    # The robots moved: every trail's end is away from its start.
    for trail in replay.trails:
        assert float(np.linalg.norm(trail[-1] - trail[0])) > 0.1
    html = replay.html
    assert html.lstrip().lower().startswith("<!doctype html>")
    match = EMBED.search(html)
    assert match is not None
    data = base64.b64decode(match.group(1))
    assert len(data) > 10_000
    # One document: no script, style sheet or image loaded from elsewhere.
    assert not re.search(r"<script[^>]+src=", html)
    assert not re.search(r"<link[^>]+rel=\"?stylesheet", html)
    assert replay.size < 3_000_000


def test_the_replay_button_exports_the_run_so_far_with_the_overlays_shown() -> None:
    loaded = load(SCENARIOS / "round_obstacle.json")
    state = SessionState([], loaded)
    state.apply(c.SetOverlay("repulsive", True))
    _, options = replay_request(state)  # type: ignore[misc]
    assert options.duration == loaded.setup.config.duration  # at t = 0: the whole run
    state.apply(c.Step(count=150))
    got, options = replay_request(state)  # type: ignore[misc]
    assert options.duration == pytest.approx(1.5)
    assert dict(options.overlays)["repulsive"] is True
    assert got.setup is state.setup


def test_export_writes_the_file_and_refuses_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.html"
    scenario = str(SCENARIOS / "open_field.json")
    code = main(["export", scenario, "--html", str(out), "--duration", "1", "--fps", "5"])
    assert code == 0
    assert out.stat().st_size > 500_000  # the viewer itself is ~0.8 MB
    assert EMBED.search(out.read_text())
    assert "6 frames" in capsys.readouterr().out
    assert main(["export", scenario]) == 2
    assert "--html" in capsys.readouterr().err
    assert main(["export", scenario, "--html", str(tmp_path / "r.txt")]) == 2
    assert main(["export", scenario, "--html", str(out), "--controller", "nope"]) == 2
    assert main(["export", scenario, "--html", str(out), "--duration", "-1"]) == 2
    with pytest.raises(SystemExit) as e:
        main(["export", scenario, "--html", str(out), "--speed", "0"])
    assert e.value.code == 2


def test_thumbnail_draws_obstacles_trails_and_goal() -> None:
    loaded = load(SCENARIOS / "ch2_escape_2d.json")
    setup = loaded.setup
    trails = [np.array([r.x0[:2], r.x0[:2] + 1.0, r.x0[:2] + 2.0]) for r in setup.robots]
    svg = thumbnail_svg(setup, trails, width=300)
    root = ET.fromstring(svg)
    assert root.get("width") == "300"
    paths = root.findall("{http://www.w3.org/2000/svg}path")
    circles = root.findall("{http://www.w3.org/2000/svg}circle")
    filled = [p for p in paths if p.get("fill") == "#3a4252"]  # COLORS["obstacle"]
    assert len(filled) == len(setup.world.obstacles)
    trail_paths = [p for p in paths if p.get("stroke-width") == "1.8"]
    assert len(trail_paths) == len(setup.robots)
    level_curves = [p for p in paths if p.get("opacity") == "0.7"]
    assert len(level_curves) >= 5
    # Start rings, last positions and the goal (ring + dot).
    assert len(circles) == 2 * len(setup.robots) + 2


def test_figure_and_what_to_look_for_come_from_the_texts() -> None:
    assert figure_of("Escaping local minima (Fig. 2.9/2.10)", "Fig. 2.9/2.10 (§2.4.1): x") == (
        "Fig. 2.9/2.10 · §2.4.1"
    )
    assert figure_of("One round obstacle (Remark 2.2.1)", "A point. See §2.4.") == (
        "Remark 2.2.1 · §2.4"
    )
    assert figure_of("Anything", "Nothing here.").startswith("an illustration")
    watch = "Intro.\n\nWhat to watch: the robot escapes. Then it stops."
    assert look_for(watch) == "The robot escapes. Then it stops."
    bold = "A scene. **Under the standard law every robot is trapped.** More."
    assert look_for(bold) == "Under the standard law every robot is trapped."
    heading = "A scene. **Vehicle:** it has wheels. The robot slides round the block."
    assert look_for(heading) == "The robot slides round the block."
    assert markdown_inline("**a** `b` <i>") == "<b>a</b> <code>b</code> &lt;i&gt;"


def test_gallery_builds_an_index_with_a_card_per_scenario(tmp_path: Path) -> None:
    only = ("open_field", "ch2_escape_3d")
    entries = build_gallery(tmp_path, duration=1.0, fps=5.0, only=only)
    assert [e.name for e in entries] == sorted(only)
    assert all(e.error is None for e in entries)
    index = (tmp_path / "index.html").read_text()
    for e in entries:
        assert (tmp_path / f"{e.name}.html").stat().st_size > 500_000
        ET.fromstring((tmp_path / f"{e.name}.svg").read_text())  # well-formed
        assert f'href="{e.name}.html"' in index and f'src="{e.name}.svg"' in index
    assert "Reproduces: Fig. 2.11 · §2.4.2" in index
    assert index.count('class="card"') == 2
    # Every built-in scenario would get a card with a figure and a text to look for.
    for path in scenario_files():
        loaded = load(path)
        assert figure_of(loaded.title, loaded.description)
        assert len(look_for(loaded.description)) > 40
