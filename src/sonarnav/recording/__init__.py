"""Recordings of a flight, simulated or real: the recorder interface
(``DecisionRecord``, ``Recorder``) and MCAP files for Foxglove (``mcap_recorder``,
with the message schemas of ``foxglove_schemas``)."""

from sonarnav.recording.base import DecisionRecord, Recorder

__all__ = ["DecisionRecord", "Recorder"]
