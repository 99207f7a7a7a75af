"""The document's files: *Save* in the work folder and *Upload JSON* (session thread).

The handlers of :class:`~sandbox.session.edit_commands.Save` and
:class:`~sandbox.session.edit_commands.Upload`.  Saving goes through
:func:`sandbox.session.savefiles.save` (validated, atomic, only inside the work
folder); a saved file joins the *Scenario* dropdown and becomes the scenario shown.
An upload is parsed as ``reactive-sandbox validate`` parses a file, and an invalid
one lists every fault while the scene stays.  They see the session as a
:class:`Shelf` (what they change of it).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Protocol

from sandbox.scenario import ScenarioError, parse_scenario
from sandbox.session.document import SHOWN, Document
from sandbox.session.edit_commands import Save, Upload
from sandbox.session.loader import Loaded, ScenarioChoice, loaded, with_choice
from sandbox.session.notices import Notice
from sandbox.session.savefiles import SaveError, save
from sandbox.sim.setup import setup_from_scenario

__all__ = ["Shelf", "save_document", "upload"]


class Shelf(Protocol):
    """The session as saving and uploading see it
    (:class:`~sandbox.session.state.SessionState`)."""

    document: Document
    choices: list[ScenarioChoice]
    choices_rev: int
    loaded: Loaded | None
    error: str | None

    def notify(self, notice: Notice) -> None: ...

    def show(self, loaded: Loaded) -> None: ...


def save_document(shelf: Shelf, cmd: Save) -> None:
    """Save the document as ``cmd.name``.json in the work folder (refusals are notices)."""
    document = shelf.document
    if document.data is None or document.scenario is None or document.setup is None:
        shelf.notify(Notice("Cannot save", "this scenario was not loaded from a file", "yellow"))
        return
    if document.workdir is None:
        shelf.notify(Notice("Cannot save", "this server has no work folder", "yellow"))
        return
    try:
        path = save(document.workdir, cmd.name, document.data)
    except SaveError as exc:
        document.faults = exc.faults
        body = "\n".join(exc.faults[:SHOWN]) or str(exc)
        shelf.notify(Notice(str(exc) if exc.faults else "Not saved", body, "yellow"))
        return
    data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    choices = with_choice(shelf.choices, path)
    if choices is not None:
        shelf.choices = choices
        shelf.choices_rev += 1
    shelf.loaded = loaded(document.scenario, document.setup, path, data)
    shelf.notify(Notice("Saved", f"{path.name} in {path.parent}", "green"))


def upload(shelf: Shelf, cmd: Upload) -> None:
    """Show the uploaded file, or list its faults with the scene left as it was."""
    name = Path(cmd.name).name or "upload.json"
    document = shelf.document
    try:
        text = cmd.content.decode("utf-8")
        scenario = parse_scenario(text, name)
        data = json.loads(text.lstrip("\ufeff"))
    except UnicodeDecodeError as exc:
        fault = f"not valid UTF-8 (byte {exc.start})"
        document.faults = [fault]
        document.rev += 1
        shelf.notify(Notice(f"Refused: upload {name}", fault, "yellow"))
        return
    except ScenarioError as exc:
        document.faults = list(exc.faults)  # every fault in the panel; the scene stays
        shown = name.replace("`", "'")
        shelf.error = f"**Cannot load `{shown}`** ({len(exc.faults)} faults):\n\n" + "\n".join(
            "- `{}`".format(f.replace("`", "'")) for f in exc.faults
        )  # code spans: shown verbatim, never as HTML
        shelf.notify(Notice(f"Cannot load {name}", "\n".join(exc.faults[:SHOWN])))
        return
    shelf.show(loaded(scenario, setup_from_scenario(scenario), None, data))
    shelf.notify(Notice("Uploaded", name, "green"))
