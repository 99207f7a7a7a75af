"""``reactive-sandbox gallery``: every built-in scenario as a replay, and an index.

For each scenario file of the catalog this writes ``NAME.html`` (the offline
replay of :mod:`sandbox.ui.replay`) and ``NAME.svg`` (the thumbnail of
:mod:`sandbox.export.thumbnail`), then ``index.html``: one card per scenario with its
thumbnail (a link to the replay), its title, the thesis figure it reproduces and
what to look for.  Both texts come from the scenario's own ``title`` and
``description`` (format v1 has no field for them):

- the figure: the ``Fig.``/``Figs.``, ``Theorem``, ``Remark`` and equation
  references of the title (else of the description's first sentence), and the
  first ``§`` of the description;
- what to look for: the description's paragraph opening "What to watch:" when it
  has one, else its bold sentences (``**…**``), else its first two sentences.

Progress goes to ``log`` (stderr), one line per scenario.
"""

from __future__ import annotations

import html
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from sandbox.sim.trace import write_atomic

__all__ = ["GalleryEntry", "build_gallery", "figure_of", "look_for", "markdown_inline"]

_FIG = re.compile(r"Figs?\.\s?\d+\.\d+(?:\s?[–/-]\s?\d+\.\d+)?")
_REF = re.compile(r"(?:Theorem|Remark|Definition|Lemma)\s\d+(?:\.\d+)*|\(\d+\.\d+\.\d+\)")
_SECTION = re.compile(r"§\s?\d+(?:\.\d+)*")
_SENTENCE = re.compile(r"(?<=[.!?])\s+(?=[A-Z*(`])")
#: Words of a sentence that says what a robot does (for "what to look for").
_BEHAVIOUR = re.compile(
    r"\b(escape|trap|reach|converg|detour|dodge|slide|slides|carried|follow|circulat|"
    r"stops|rest|chatter|passes|close up|oscillat|saddle|goes round)",
    re.I,
)
#: Characters of "what to look for" shown on a card (the full text is one click away).
LOOK_FOR_CHARS = 420


@dataclass(frozen=True)
class GalleryEntry:
    """One card of the index."""

    name: str
    title: str
    figure: str
    look_for: str
    description: str
    replay: str | None = None
    thumbnail: str | None = None
    size: int = 0
    sim_time: float = 0.0
    speed: float = 1.0
    robots: int = 0
    reached: int = 0
    seconds: float = 0.0
    error: str | None = None


def figure_of(title: str, description: str) -> str:
    """The thesis figure (or theorem, remark, equation) a scenario reproduces."""
    first = _SENTENCE.split(description.strip(), maxsplit=1)[0] if description else ""
    refs = _FIG.findall(title) or _FIG.findall(first)
    refs += [r for r in _REF.findall(title) if r not in refs]
    if not refs:
        refs = _REF.findall(first)[:1]
    section = _SECTION.search(description or "")
    if section is not None:
        refs.append(section.group(0).replace(" ", ""))
    if not refs:
        chapter = re.search(r"Ch\.\s?\d", title + " " + first)
        return chapter.group(0) if chapter else "an illustration, not a figure of the thesis"
    return " · ".join(dict.fromkeys(refs))


def look_for(description: str) -> str:
    """What to look for in the replay (Markdown), from the description."""
    text = (description or "").strip()
    for paragraph in re.split(r"\n\s*\n", text):
        p = paragraph.strip()
        if p.lower().startswith("what to watch:"):
            watch = p.split(":", 1)[1].strip()
            return _shorten(watch[:1].upper() + watch[1:])
    # A bold phrase opening a paragraph is its heading ("**Departures from the thesis**").
    inline = re.sub(r"(^|\n\s*\n)\s*\*\*[^*]+?\*\*", r"\1", text)
    bold = [b.strip() for b in re.findall(r"\*\*(.+?)\*\*", inline, flags=re.S)]
    claims = [b for b in bold if len(b.split()) >= 5 and not b.endswith(":")]
    if claims:
        return _shorten(" ".join(claims))
    plain = re.sub(r"\*\*[^*]{0,60}?:\*\*\s*", "", text)  # bold headings ("**Vehicle:**")
    plain = re.sub(r"\*\*([^*]+?)\*\*", r"\1", plain)
    sentences = _SENTENCE.split(re.split(r"\n\s*\n", plain)[0])
    told = [s for s in sentences[1:] if _BEHAVIOUR.search(s)]
    return _shorten(" ".join(s[:1].upper() + s[1:] for s in told[:2] or sentences[:2]))


def _shorten(text: str, limit: int = LOOK_FOR_CHARS) -> str:
    if len(text) <= limit:
        return text
    sentences = _SENTENCE.split(text)
    out = sentences[0]
    for s in sentences[1:]:
        if len(out) + 1 + len(s) > limit:
            break
        out += " " + s
    return out if len(out) <= limit else out[: limit - 1].rstrip() + "…"


def markdown_inline(text: str) -> str:
    """The scenario texts' Markdown subset as HTML: escaped, ``**bold**``, `` `code` ``."""
    out = html.escape(text, quote=False)
    out = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", out, flags=re.S)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return out.replace("\n\n", "<br><br>")


def build_gallery(
    out: Path,
    *,
    duration: float | None = None,
    fps: float = 10.0,
    only: tuple[str, ...] = (),
    log: TextIO | None = None,
) -> list[GalleryEntry]:
    """Write the gallery into ``out`` (an existing folder); returns its entries.

    ``duration`` caps each scenario's simulated seconds; ``only`` keeps the files
    whose stem is listed.  A scenario that fails is listed with its error.
    """
    from sandbox.export.thumbnail import thumbnail_svg
    from sandbox.scenario.catalog import scenario_files
    from sandbox.scenario.viewport import view_of
    from sandbox.session.loader import LoadError, load
    from sandbox.ui.replay import ReplayOptions, record_replay

    files = [f for f in scenario_files() if not only or f.stem in only]
    entries: list[GalleryEntry] = []
    for n, path in enumerate(files, 1):
        start = time.perf_counter()
        try:
            loaded = load(path)
        except LoadError as e:
            entries.append(GalleryEntry(path.stem, path.stem, "", "", "", error=str(e)))
            _say(log, f"[{n}/{len(files)}] {path.stem}: cannot load: {e}")
            continue
        base = dict(
            name=path.stem,
            title=loaded.title,
            figure=figure_of(loaded.title, loaded.description),
            look_for=look_for(loaded.description),
            description=loaded.description,
        )
        own = float(loaded.setup.config.duration)
        cut = own if duration is None else min(own, duration)
        try:
            replay = record_replay(loaded, ReplayOptions(fps=fps, duration=cut))
            write_atomic(out / f"{path.stem}.html", replay.html.encode("utf-8"))
            svg = thumbnail_svg(loaded.setup, replay.trails, view=view_of(loaded.data))
            write_atomic(out / f"{path.stem}.svg", svg.encode("utf-8"))
        except Exception as e:  # one scenario's failure does not stop the gallery
            entries.append(GalleryEntry(**base, error=f"{type(e).__name__}: {e}"))  # type: ignore[arg-type]
            _say(log, f"[{n}/{len(files)}] {path.stem}: failed: {type(e).__name__}: {e}")
            continue
        entry = GalleryEntry(
            **base,  # type: ignore[arg-type]
            replay=f"{path.stem}.html",
            thumbnail=f"{path.stem}.svg",
            size=replay.size,
            sim_time=replay.sim_time,
            speed=replay.speed,
            robots=len(replay.reached),
            reached=sum(replay.reached),
            seconds=time.perf_counter() - start,
        )
        entries.append(entry)
        _say(
            log,
            f"[{n}/{len(files)}] {path.stem}: {entry.sim_time:.0f} s simulated, "
            f"{entry.reached}/{entry.robots} reached, {entry.size / 1e6:.2f} MB "
            f"({entry.seconds:.1f} s)",
        )
    write_atomic(out / "index.html", index_html(entries).encode("utf-8"))
    return entries


def _say(log: TextIO | None, line: str) -> None:
    if log is not None:
        print(line, file=log, flush=True)


_STYLE = """
body{font-family:system-ui,sans-serif;margin:2rem auto;max-width:72rem;padding:0 1rem;
color:#1d2330;background:#fafbfc}
h1{font-size:1.6rem;margin-bottom:.2rem}
.lead{color:#555;margin-top:0}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(20rem,1fr));gap:1.2rem}
.card{background:#fff;border:1px solid #dde1e8;border-radius:8px;padding:.8rem}
.card img{width:100%;height:15rem;object-fit:contain;border-radius:4px;background:#f6f7fa}
.card h2{font-size:1.05rem;margin:.5rem 0 .2rem}
.fig{color:#2166d6;font-size:.9rem;margin:.1rem 0 .4rem}
.look{font-size:.9rem;line-height:1.35}
.meta{color:#666;font-size:.8rem;margin-top:.4rem}
details{font-size:.85rem;color:#333;margin-top:.4rem}
.error{color:#b00020}
code{font-size:.85em;background:#f0f2f5;padding:0 .2em;border-radius:3px}
"""


def _card(e: GalleryEntry) -> str:
    title = html.escape(e.title)
    if e.error is not None:
        return (
            f'<div class="card"><h2>{title}</h2>'
            f'<p class="error">Not exported: {html.escape(e.error)}</p></div>'
        )
    speed = "real time" if e.speed == 1.0 else f"{e.speed:g}× real time"
    return (
        f'<div class="card" id="{html.escape(e.name)}">'
        f'<a href="{e.replay}"><img src="{e.thumbnail}" alt="{title}" loading="lazy"></a>'
        f'<h2><a href="{e.replay}">{title}</a></h2>'
        f'<p class="fig">Reproduces: {html.escape(e.figure)}</p>'
        f'<p class="look"><b>What to look for:</b> {markdown_inline(e.look_for)}</p>'
        f'<p class="meta">{e.sim_time:.0f} s simulated, played at {speed} · '
        f"{e.reached} of {e.robots} robots reached the goal · replay "
        f"{e.size / 1e6:.1f} MB · <code>{html.escape(e.name)}.json</code></p>"
        f"<details><summary>Scenario description</summary>"
        f"{markdown_inline(e.description)}</details></div>"
    )


def index_html(entries: list[GalleryEntry]) -> str:
    """The gallery's index page (self-contained: inline style, relative links)."""
    cards = "\n".join(_card(e) for e in entries)
    return (
        '<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        "<title>Reactive Control Sandbox: gallery</title>"
        f"<style>{_STYLE}</style></head><body>"
        "<h1>Reactive Control Sandbox: gallery</h1>"
        '<p class="lead">Replays of the built-in scenarios of the sandbox for <i>Reactive '
        "Control of Autonomous Dynamical Systems</i> (2010). Click a picture to open its "
        "replay: it plays offline in this browser (drag to orbit, scroll to zoom, the bar "
        "at the bottom pauses and scrubs). Pictures: the trails (colour per robot), the "
        "start rings, the goal (green) and level curves of the composite potential P."
        f'</p><div class="grid">\n{cards}\n</div>'
        '<p class="meta">Made with <code>reactive-sandbox gallery</code>.</p>'
        "</body></html>\n"
    )
