"""Training data and scores for spotting gestures in streams.

This package makes what the run-time spotters in :mod:`wigwag.recognizers.spotting` learn
from and are scored by; it cannot live there, since ``learn`` imports ``recognizers`` and
not the other way round. The modules mirror the run-time ones:

- :mod:`.detector`: windows for :class:`~wigwag.recognizers.spotting.detector.GestureSpotter`'s
  detector, cut from isolated gestures played back to back with still pauses.
- :mod:`.frames`: per-frame labelled streams for
  :class:`~wigwag.recognizers.spotting.frames.FrameSpotter`, recordings held apart, and the
  SFINGE3D score over many recordings.
- :mod:`.paths`: the live fingertip-path spotter's streams, point-history gestures between
  real non-gesture motion taken from SFINGE3D's recordings.
"""
