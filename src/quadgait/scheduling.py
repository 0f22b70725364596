"""How does the control loop get a core the moment its frame is due? Real-time scheduling.

On a busy machine an ordinary thread waits for the scheduler, and a frame starts late: a
browser rendering the studio's 3D view in software (no GPU) keeps both cores of a small machine
busy, and the robot then missed 0.6% of its frames. Linux's SCHED_FIFO runs a thread ahead of
every ordinary one. `quadgait robot` asks for it for its control loop and for the link's
thread (and a real robot's servo watchdog), where the system allows it (root, CAP_SYS_NICE, or
an `rtprio` limit in /etc/security/limits.conf); elsewhere it runs as before and says so once
in its log. Threads started for background work (a recording's writer, the step limits'
replies) go back to ordinary scheduling, niced, so that they never compete with the loop; the
costly work itself runs in a process of its own (`quadgait.link.background`), since a thread
preempted while it holds the interpreter's lock holds up the loop as well.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading

log = logging.getLogger("quadgait.robot")

PRIORITY = 10
"""SCHED_FIFO priority (1–99) of the control loop and the link: above every ordinary thread,
below the kernel's own real-time work (its interrupt threads run at 50)."""


def raise_priority(what: str) -> bool:
    """Run the calling thread (`what`, for the log) ahead of ordinary threads, if allowed."""
    if not hasattr(os, "sched_setscheduler"):
        log.info("%s: no real-time scheduling on this system", what)
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
    except OSError as error:
        log.info(
            "%s runs without real-time priority (%s; it needs root, CAP_SYS_NICE or an rtprio "
            "limit): on a busy machine its frames may start late",
            what,
            error.strerror or error,
        )
        return False
    log.info("%s runs at real-time priority %d (SCHED_FIFO)", what, PRIORITY)
    return True


def background(nice: int = 10) -> None:
    """Make the calling thread an ordinary one, `nice` below the rest: for work a real-time
    thread starts (a thread inherits its creator's scheduling) that must not delay it."""
    if hasattr(os, "sched_setscheduler"):
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    if hasattr(os, "setpriority"):
        with contextlib.suppress(OSError):  # Linux: a thread has its own nice value
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), nice)
