"""The document's files: *Save* in the work folder and *Upload JSON* (session thread).

Split from :mod:`sandbox.session.document`, whose :meth:`~sandbox.session.document.Document.apply`
calls these.  Saving goes through :func:`sandbox.session.savefiles.save` (validated,
atomic, only inside the work folder); an upload is parsed as ``reactive-sandbox
validate`` parses a file, and an invalid one lists every fault while the scene stays.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sandbox.scenario import ScenarioError, parse_scenario
from sandbox.session.notices import Notice
from sandbox.session.savefiles import SaveError, save, scenario_label
from sandbox.sim.setup import setup_from_scenario

if TYPE_CHECKING:
    from sandbox.session.document import Document
    from sandbox.session.edit_commands import Upload
    from sandbox.session.state import SessionState

__all__ = ["save_document", "upload"]

#: At most this many faults are listed in one notification (all are in the panel).
SHOWN = 6


def save_document(document: Document, state: SessionState, name: str) -> None:
    """Save the document as ``name``.json in the work folder (refusals become notices)."""
    assert document.data is not None
    if document.workdir is None:
        state.notify_refusal("Cannot save", "this server has no work folder")
        return
    try:
        path = save(document.workdir, name, document.data)
    except SaveError as exc:
        document.faults = exc.faults
        body = "\n".join([*exc.faults[:SHOWN]]) or str(exc)
        state.notify_refusal(str(exc) if exc.faults else "Not saved", body)
        return
    _saved(document, state, path, json.loads(path.read_text(encoding="utf-8")))


def _saved(document: Document, state: SessionState, path: Path, data: dict[str, Any]) -> None:
    """The scene was saved as ``path``: it is in the catalog and the one shown."""
    from sandbox.session.loader import ScenarioChoice, loaded

    assert state.setup is not None and document.scenario is not None
    if all(ch.path.resolve() != path.resolve() for ch in state.choices):
        label = scenario_label(path, saved=True)
        if label in {ch.label for ch in state.choices}:
            label = f"{label} ({path.parent.name}/{path.name})"
        state.choices = [*state.choices, ScenarioChoice(label, path)]
        state.choices_rev += 1
    state.loaded = loaded(document.scenario, state.setup, path, data)
    state.notify(Notice("Saved", f"{path.name} in {path.parent}", "green"))


def upload(document: Document, state: SessionState, cmd: Upload) -> None:
    """Show the uploaded file, or list its faults with the scene left as it was."""
    name = Path(cmd.name).name or "upload.json"
    try:
        text = cmd.content.decode("utf-8")
        scenario = parse_scenario(text, name)
        data = json.loads(text.lstrip("\ufeff"))
    except UnicodeDecodeError as exc:
        document.refuse(state, f"upload {name}", [f"not valid UTF-8 (byte {exc.start})"])
        return
    except ScenarioError as exc:
        document.faults = list(exc.faults)  # every fault in the panel; the scene stays
        shown = name.replace("`", "'")
        state.error = f"**Cannot load `{shown}`** ({len(exc.faults)} faults):\n\n" + "\n".join(
            "- `{}`".format(f.replace("`", "'")) for f in exc.faults
        )  # code spans: shown verbatim, never as HTML
        state.notify(Notice(f"Cannot load {name}", "\n".join(exc.faults[:SHOWN])))
        return
    from sandbox.session.loader import loaded

    state.show(loaded(scenario, setup_from_scenario(scenario), None, data))
    state.notify(Notice("Uploaded", name, "green"))
