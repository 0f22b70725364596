"""How do the keys drive? While held, as teleoperation tools and games do.

A drive key held down walks at its speed (`KEY_SPEEDS`) on its axis; let go, that axis comes
back to zero, and the other axes keep theirs. Of two keys held on one axis (W, then S), the
newest decides; let go of it and the other one drives again. Space stops everything.

viser's hotkeys hear a key go down, never come up. So the page gets a few lines of JavaScript
(`LET_GO_SCRIPT`) that say when a drive key comes up: they press it again with Ctrl+Alt+Shift,
the hotkey `let_go_hotkey` that means "let go of it". The script also swallows a held key's
auto-repeat (one press is one press), and lets go of every key held when the page loses focus
(it would never hear them come up). `HeldKeys` keeps which keys are down.
"""

from __future__ import annotations

import json

from quadgait.studio.page_script import run_on_every_page

Key = tuple[str, str | None]
"""A drive key as viser's hotkey names it: (key, modifier)."""

KEYS: dict[Key, tuple[str, int]] = {
    ("W", None): ("vx", 1),
    ("arrowup", "shift"): ("vx", 1),
    ("S", None): ("vx", -1),
    ("arrowdown", "shift"): ("vx", -1),
    ("A", None): ("vy", 1),
    ("arrowleft", "shift"): ("vy", 1),
    ("D", None): ("vy", -1),
    ("arrowright", "shift"): ("vy", -1),
    ("Q", None): ("wz", 1),
    ("E", None): ("wz", -1),
}
"""(key, modifier) -> (axis, sign) of the drive keys. Plain arrows belong to a focused slider
(they step it); driving takes Shift+arrows."""
KEY_SPEEDS = {"vx": 0.15, "vy": 0.1, "wz": 0.75}
"""What a held key asks on its axis (m/s, m/s, rad/s): about what the ERS-210's trot walks. The
robot scales a command into its step limits; the Drive sliders ask for more."""
LET_GO_MODIFIER = "cmd/ctrl+alt+shift"


def let_go_hotkey(key: Key) -> Key:
    """The hotkey the page's script presses when `key` comes up."""
    return key[0], LET_GO_MODIFIER


def _page_key(key: Key) -> tuple[str, dict[str, object]]:
    """A drive key as the browser names it: its `code`, and its `key` and Shift."""
    name = key[0]
    if name.startswith("arrow"):
        code = "Arrow" + name.removeprefix("arrow").capitalize()
        return code, {"key": code, "shift": key[1] == "shift"}
    return f"Key{name}", {"key": name.lower(), "shift": False}


LET_GO_SCRIPT = """(() => {
  if (window.quadgaitHeldKeys) return;  // once a page (viser sends it again on a reconnect)
  const drive = DRIVE_KEYS;  // event.code -> {key, shift}
  const held = (window.quadgaitHeldKeys = new Set());
  const typing = (e) =>
    e.target instanceof Element &&
    e.target.closest("input, textarea, select, [contenteditable='true']");
  const letGo = (code) => {
    held.delete(code);
    const options = { key: drive[code].key, code, bubbles: true };
    // The let-go hotkey: the same key with Ctrl+Alt+Shift (viser's hotkeys listen here).
    Object.assign(options, { ctrlKey: true, altKey: true, shiftKey: true });
    document.documentElement.dispatchEvent(new KeyboardEvent("keydown", options));
  };
  window.addEventListener("keydown", (e) => {
    const key = drive[e.code];
    if (!key || e.ctrlKey || e.altKey || e.metaKey || e.shiftKey !== key.shift) return;
    if (held.has(e.code)) {
      if (e.repeat) e.stopImmediatePropagation();  // held: not another press
    } else if (!typing(e)) {
      held.add(e.code);
    }
  }, true);
  window.addEventListener("keyup", (e) => { if (held.has(e.code)) letGo(e.code); }, true);
  window.addEventListener("blur", () => [...held].forEach(letGo));
})();""".replace("DRIVE_KEYS", json.dumps(dict(_page_key(key) for key in KEYS)))


def send_let_go_script(gui) -> None:
    """Have every page (those open and those to come) run `LET_GO_SCRIPT`
    (tests/test_studio_browser.py checks that it works)."""
    run_on_every_page(gui, LET_GO_SCRIPT)


class HeldKeys:
    """The drive keys down now, oldest first; each change gives its axis's new speed."""

    def __init__(self) -> None:
        self._down: list[Key] = []

    def press(self, key: Key) -> tuple[str, float]:
        """`key` went down: (its axis, that axis's speed now)."""
        if key in self._down:
            self._down.remove(key)
        self._down.append(key)
        axis = KEYS[key][0]
        return axis, self.speed(axis)

    def let_go(self, key: Key) -> tuple[str, float] | None:
        """`key` came up: (its axis, that axis's speed now), None if it was not down (space
        stopped everything since)."""
        if key not in self._down:
            return None
        self._down.remove(key)
        axis = KEYS[key][0]
        return axis, self.speed(axis)

    def speed(self, axis: str) -> float:
        """What the keys ask on `axis`: the newest key held on it decides; none, zero."""
        for key in reversed(self._down):
            if KEYS[key][0] == axis:
                return KEYS[key][1] * KEY_SPEEDS[axis]
        return 0.0

    def clear(self) -> None:
        self._down.clear()
