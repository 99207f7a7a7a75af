"""A page whose server went away says so.

viser's page keeps showing the last frame ("▶ playing") when the server dies.
The session publishes a heartbeat (a tiny HTML element whose attribute changes
once a second, ≈ 80 bytes/s); a script on the page (run once, from an image's
``onerror``: viser renders HTML elements as markup, not scripts) shows a red
banner when no heartbeat arrived for :data:`SILENCE_S` seconds, and removes it
if they resume.
"""

from __future__ import annotations

import time

import viser

__all__ = ["SILENCE_S", "Heartbeat"]

#: Seconds without a heartbeat before the page says it is disconnected.
SILENCE_S = 6.0
BANNER = (
    "⚠ Disconnected: the sandbox server stopped or the connection dropped. "
    "What you see is no longer live; reload the page once the server runs again."
)
_SCRIPT = (
    "if(!window.__rcsWatch){window.__rcsWatch=1;var last=Date.now(),seen='';"
    "setInterval(function(){var e=document.querySelector('[data-rcs-beat]');"
    "var v=e?e.getAttribute('data-rcs-beat'):'';if(v!==seen){seen=v;last=Date.now();}"
    "var b=document.getElementById('rcs-gone');var gone=Date.now()-last>SILENCE;"
    "if(gone&&!b){b=document.createElement('div');b.id='rcs-gone';b.textContent=BANNER;"
    "b.style.cssText='position:fixed;top:0;left:0;right:0;z-index:99999;background:#c62828;"
    "color:#fff;font:600 15px sans-serif;padding:10px 16px;text-align:center';"
    "document.body.appendChild(b);}if(!gone&&b){b.remove();}},1000);}"
)


class Heartbeat:
    """The watchdog script and the heartbeat of one tab (session loop thread only)."""

    def __init__(self, gui: viser.GuiApi) -> None:
        script = _SCRIPT.replace("SILENCE", str(int(SILENCE_S * 1000))).replace(
            "BANNER", repr(BANNER)
        )
        gui.add_html(f'<img src="x:" alt="" style="display:none" onerror="{script}">', order=-2)
        self._beat = gui.add_html('<span data-rcs-beat="0"></span>', order=-1.5)
        self._n = 0
        self._last = 0.0

    def beat(self, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        if now - self._last < 1.0:
            return
        self._last = now
        self._n += 1
        self._beat.content = f'<span data-rcs-beat="{self._n}"></span>'
