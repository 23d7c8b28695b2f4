# Gesture onsets for benchmarks/bench_latency.py: frame numbers only, no data. An onset is
# the first frame on which the gesture's shape is fully shown. Labelled by eye, taken
# from the frame ranges of benchmarks/labels/shipped_media.yaml (which were labelled by
# stepping through each video frame by frame): the first frame of the range that names
# the gesture. `gesture` is the name each hand set gives the shape (its teleop profile
# maps it to the command the benchmark waits for).
videos/open_hand.mp4:
  # The relaxed hand hangs down and opens over frames 0-45; from 46 it is held open,
  # palm out, fingers down (shipped_media.yaml: open_palm from 46).
  kind: stop
  onset: 46
  gesture: {canned: open_palm, finger_bits: stop}
videos/thumbs_up.mp4:
  # A fist rises into view (frames 22-52); the thumb is up from frame 53
  # (shipped_media.yaml: thumb_up from 53).
  kind: static
  onset: 53
  gesture: {canned: thumb_up}
# Dynamic gestures: SFINGE3D Sequences_dev's own sequencesGT.csv (start and end frames),
# not labelled here. Arm signals: the synthetic operator's script (SyntheticOperator.truth),
# not labelled here.
