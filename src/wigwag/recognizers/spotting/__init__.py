"""Spotting gestures in a stream: where a performance starts and ends, each reported once.

- :mod:`.detector`: :class:`~.detector.GestureSpotter`, a still/moving detector over sliding
  windows, and :func:`~.detector.match_detections`, the rule that scores detections.
- :mod:`.frames`: :class:`~.frames.FrameSpotter`, which names every frame from its context.
- :mod:`.context`: the per-frame context features the frame spotter reads.

Their training data is made in :mod:`wigwag.learn.spotting`, a package whose modules
mirror these (``learn`` sits above ``recognizers``).
"""
