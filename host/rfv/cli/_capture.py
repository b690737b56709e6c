"""Opening a capture for a subcommand: read it (with a progress bar) and say in one line on
stderr when the file was not closed or is damaged (one more line per damaged stretch: where,
what, how many samples), so the figures that follow are read for what they are. Exit status of
such commands: 0 for a complete or unclosed capture, 1 when part of it was damaged
(`damage_status`)."""

from __future__ import annotations

import sys


def open_capture(path: str, command: str):
    """rfv.capture.read_capture(path), warning on stderr about an unclosed or damaged file."""
    from rfv.capture import read_capture

    cap = read_capture(path, progress=True)
    note = cap.notice()
    if note:
        print(f"rfv {command}: warning: {note}", file=sys.stderr)
    lines = cap.damage_report()
    for line in lines[:MAX_DAMAGE_LINES]:
        print(f"rfv {command}: damage: {line}", file=sys.stderr)
    if len(lines) > MAX_DAMAGE_LINES:
        print(f"rfv {command}: damage: ... and {len(lines) - MAX_DAMAGE_LINES} more damaged "
              "stretches", file=sys.stderr)
    return cap


#: Damaged stretches listed one per line; more are counted.
MAX_DAMAGE_LINES = 10


def damage_status(cap) -> int:
    """The exit status of a command that read `cap`: 1 when part of it was damaged (everything
    intact was used and the damage was reported), else 0."""
    return 1 if cap.damaged else 0
