"""How is a run kept, to open in Foxglove or to replay? MCAP recordings with Foxglove schemas.

* `quadgait.record.channels` — the channels: topics, JSON schemas, one frame's messages;
* `quadgait.record.recorder` — `Recorder`: one `frame(...)` call per motion frame, written
  off the caller's thread through a bounded buffer;
* `quadgait.record.reader` — `read(path)`: a recording back as arrays, or a clear error.

What is recorded, in which units and frames, and how to open it: docs/recordings.md.
"""

from quadgait.record.reader import ChannelInfo, GaitChange, RecordedRun, read
from quadgait.record.recorder import Recorder, RecordingError, RecordingSummary

__all__ = [
    "ChannelInfo",
    "GaitChange",
    "RecordedRun",
    "Recorder",
    "RecordingError",
    "RecordingSummary",
    "read",
]
