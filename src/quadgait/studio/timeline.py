"""Which moment of a recording is shown, and how does one move through it? The Replay controls.

`Timeline` is the top of the studio's control panel when it replays a recording (`quadgait
replay run.mcap`): the file, a time scrubber (the gait changes marked on it), Play / Pause, a
step of one recorded frame back or forward, the playback speed, and a line saying the time
shown, the frame and the gait in force. Every control only asks the `ReplaySession`; its clock
thread does the work. Keys: space plays or pauses, `,` and `.` step one frame.
"""

from __future__ import annotations

import viser

from quadgait.studio.replay import SPEEDS, ReplaySession


def speed_label(speed: float) -> str:
    return f"{speed:g}×"


class Timeline:
    """The Replay folder of `gui`, working `session`; `show()` brings it up to its time."""

    def __init__(self, gui: viser.GuiApi, session: ReplaySession) -> None:
        self.session = session
        run = session.run
        source = run.settings.get("source") or "an unknown recorder"
        with gui.add_folder("Replay of a recording", expand_by_default=True):
            gui.add_markdown(
                f"**Recording** `{run.path}` — recorded by {source}: "
                f"{len(run)} frames, {session.end_time - session.start_time:.2f} s. "
                "Drag the **time** slider, or play it."
            )
            marks = tuple(
                (round(change.time, 3), change.name) for change in run.gaits if change.time > 0
            )
            self.slider = gui.add_slider(
                "time s",
                min=round(session.start_time, 3),
                max=round(session.end_time, 3),
                step=round(session.frame, 6),
                initial_value=round(session.time, 3),
                marks=marks or None,
                hint="the moment shown; marks: gait changes",
            )
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, hint="space")
            self.steps = gui.add_button_group(
                "one frame", ("◀ back", "forward ▶"), hint="step one recorded frame (, and .)"
            )
            self.speed = gui.add_dropdown(
                "speed",
                options=[speed_label(speed) for speed in SPEEDS],
                initial_value=speed_label(1.0),
                hint="playback speed, × the recorded time",
            )
            self.readout = gui.add_markdown("")
        self._shown: tuple = ()

        @self.slider.on_update
        def _(event) -> None:
            if event.client is not None:  # None: moved by the studio, to show the time
                session.seek(float(self.slider.value))

        self.play_button.on_click(lambda _: self.toggle())

        @self.steps.on_click
        def _(_) -> None:
            session.step(-1 if self.steps.value.startswith("◀") else 1)

        @self.speed.on_update
        def _(_) -> None:
            session.set_speed(float(self.speed.value.rstrip("×")))

        gui.add_command("replay: play or pause", hotkey="space").on_trigger(lambda _: self.toggle())
        gui.add_command("replay: one frame back", hotkey=",").on_trigger(lambda _: session.step(-1))
        gui.add_command("replay: one frame forward", hotkey=".").on_trigger(
            lambda _: session.step(1)
        )
        self.show()

    def toggle(self) -> None:
        if self.session.playing:
            self.session.pause()
        else:
            self.session.play()

    def show(self) -> None:
        """Bring the slider, the Play button and the readout to the session's time."""
        session = self.session
        at, playing = session.time, session.playing
        row = session.row()
        shown = (round(at, 4), playing, session.speed, row)
        if shown == self._shown:
            return
        self._shown = shown
        self.slider.value = round(at, 3)
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY
        self.readout.content = readout(session, at, row, playing)


def readout(session: ReplaySession, at: float, row: int, playing: bool) -> str:
    """The line under the scrubber: time, frame, gait in force and since when."""
    run = session.run
    change = session.change_at(at)
    state = f"playing at {speed_label(session.speed)}" if playing else "paused"
    gait = " · no gait recorded (the controls show the robot's default)"
    if change is not None:
        modified = " (modified)" if session.modified else ""
        gait = f" · gait **{change.name}**{modified} since {change.time:.2f} s ({change.source})"
    return (
        f"t = **{at:.3f} s** of {session.end_time:.3f} s · frame {int(run.frame_index[row])} · "
        f"{state}{gait}"
    )
