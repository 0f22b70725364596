"""The robot link: the live-tuning protocol between a robot and its clients (paper §5).

* `quadgait.link.protocol` — the JSON-lines messages, version 1, and their validation.

The real-time robot process, its TCP server and the Python client are to come (issue 4).
"""
