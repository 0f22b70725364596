"""How does the studio run a few lines of its own JavaScript on every page?

viser has no public call for a page's own script. `run_on_every_page` sends the message viser
sends plotly.js with; viser keeps it for pages that open later and sends it again on a
reconnect, so a script guards itself against running twice (a flag on `window`). The scripts
themselves live beside what they mend: the held drive keys (`quadgait.studio.keys`), the live
charts' axes (`quadgait.studio.live`).
"""

from __future__ import annotations

from viser import _messages


def run_on_every_page(gui, source: str) -> None:
    """Have every page (those open and those to come) run the JavaScript `source`."""
    gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=source))
