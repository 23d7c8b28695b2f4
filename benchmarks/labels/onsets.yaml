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
  # Sets only benchmarks/bench_filter_curve.py runs here (bench_latency's stop row keeps
  # the two above): open_close_pointer names the held palm Open from frame 46.
  curve_gesture: {open_close_pointer: Open}
videos/thumbs_up.mp4:
  # A fist rises into view (frames 22-52); the thumb is up from frame 53
  # (shipped_media.yaml: thumb_up from 53).
  kind: static
  onset: 53
  gesture: {canned: thumb_up}
# Static instances from photos (real photos, held; not video): each HaGRID-style photo of
# hagrid_photos/none whose gesturing hand shows a shape some shipped profile maps to motion
# (its shape from shipped_media.yaml, labelled by eye), made into a clip at 25 fps:
# `onset` black frames with no hand, then the photo held for `held` frames. The onset is the
# first photo frame. `gesture` names the shape in each hand set whose teleop profile maps it
# to a motion command: canned thumb_down / pointing_up, hand27 Dislike (thumb down),
# open_close_pointer Pointer (index up). finger_bits maps neither shape to motion.
hagrid_photos/none/00af1db1-7c86-4e9b-9383-1fbd06c3492d.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
hagrid_photos/none/00b85ea4-8c5d-4302-b847-0a5de1d7dab2.jpg:  # pointing up
  {kind: static, onset: 10, held: 40, gesture: {canned: pointing_up, open_close_pointer: Pointer}}
hagrid_photos/none/00c84257-800d-4032-9e64-e47eb97005f5.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
hagrid_photos/none/0a038096-c14f-46ac-9155-980161ebc440.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
hagrid_photos/none/0a0ef3d2-2560-4a93-904d-437189fffbf2.jpg:  # pointing up
  {kind: static, onset: 10, held: 40, gesture: {canned: pointing_up, open_close_pointer: Pointer}}
hagrid_photos/none/0a272153-56c7-42d5-a17d-cd307a1cd6d4.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
hagrid_photos/none/0a4a8907-1950-4e43-9a03-1740e78224ef.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
hagrid_photos/none/0a4bc2da-f5b3-48cd-8f0d-c61dbd08ba53.jpg:  # pointing up
  {kind: static, onset: 10, held: 40, gesture: {canned: pointing_up, open_close_pointer: Pointer}}
hagrid_photos/none/0a71a6e8-bb06-4ed0-a60b-c2a602fce261.jpg:  # pointing up
  {kind: static, onset: 10, held: 40, gesture: {canned: pointing_up, open_close_pointer: Pointer}}
hagrid_photos/none/0a787971-9377-4888-803f-aef21863ef7d.jpg:  # thumb down
  {kind: static, onset: 10, held: 40, gesture: {canned: thumb_down, hand27: Dislike}}
# Dynamic gestures: SFINGE3D Sequences_dev's own sequencesGT.csv (start and end frames),
# not labelled here. Arm signals: the synthetic operator's script (SyntheticOperator.truth),
# not labelled here.
