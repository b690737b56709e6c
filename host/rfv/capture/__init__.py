"""Captures: crash-safe MCAP recordings of a telemetry link, and their reader.

See rfv.capture.topics for the channels and schemas, rfv.capture.writer.CaptureWriter for
writing and rfv.capture.reader.read_capture for reading (complete, unclosed, damaged or
truncated files).
"""

from rfv.capture.reader import Capture, Damage, RawStream, read_capture
from rfv.capture.writer import CaptureWriter

__all__ = ["Capture", "CaptureWriter", "Damage", "RawStream", "read_capture"]
