"""The studio: design a gait in the browser while the robot walks it (`quadgait studio`).

    from quadgait.studio import Studio
    studio = Studio("127.0.0.1", 7710)      # a robot already running (`quadgait robot`)
    print(studio.url)                        # http://127.0.0.1:8080

Modules: `app` (the page, composed of the parts below), `session` (the connection to the robot,
its threads and reconnection), `panel` (the Gait, Drive and View tabs), `controls` (which
parameters, in which units and ranges), `scene` (the 3D robot, traces, step-limit regions,
camera), `figures` (the paper's Figs. 2, 3, 7 in plotly) and `figure_panel` (when they are
redrawn), `live` (measured speed, attitude and servo use from telemetry), `kinematic` (the
engine's preview without physics), `launch` (starting a simulated robot for the studio),
`recording` (the Record button), `replay` (a recording played back as a robot), `timeline`
(its scrubber: `quadgait replay run.mcap`), `keys` (the drive keys, driving while held) and
`gate` (beyond loopback, the page only for those who present its secret).
"""

from quadgait.studio.app import Studio

__all__ = ["Studio"]
