# What the shared media show, labelled by eye for benchmarks/eval_shipped_models.py: frame
# numbers and file names only, no data. Labels are the canned set's names; null marks frames
# not scored (a relaxed hand between shapes). "nothing" marks a shape none of the shipped
# hand models has.
videos/thumbs_up.mp4:
  # A fist rises into view from the bottom (frames 22-52); the thumb is up from frame 53.
  - {from: 0, to: 52, label: closed_fist}
  - {from: 53, label: thumb_up}
videos/open_hand.mp4:
  # A relaxed hand hangs down and opens (0-45), then is held open, palm out, fingers down.
  - {from: 0, to: 45, label: null}
  - {from: 46, label: open_palm}
hagrid_photos/call:
  - {from: 0, label: nothing}     # thumb and little finger out
hagrid_photos/rock:
  - {from: 0, label: nothing}     # index and little finger out
hagrid_photos/four:
  - {from: 0, label: four}        # four fingers, thumb folded
# HaGRID's "none" photos show one hand making no gesture beside the other making one: in
# these ten the gesturing hand (the one MediaPipe finds) is a thumb down or an index up.
hagrid_photos/none:
  - {from: 0, to: 0, label: thumb_down}  # 00af1db1-7c86-4e9b-9383-1fbd06c3492d.jpg
  - {from: 1, to: 1, label: pointing_up}  # 00b85ea4-8c5d-4302-b847-0a5de1d7dab2.jpg
  - {from: 2, to: 2, label: thumb_down}  # 00c84257-800d-4032-9e64-e47eb97005f5.jpg
  - {from: 3, to: 3, label: thumb_down}  # 0a038096-c14f-46ac-9155-980161ebc440.jpg
  - {from: 4, to: 4, label: pointing_up}  # 0a0ef3d2-2560-4a93-904d-437189fffbf2.jpg
  - {from: 5, to: 5, label: thumb_down}  # 0a272153-56c7-42d5-a17d-cd307a1cd6d4.jpg
  - {from: 6, to: 6, label: thumb_down}  # 0a4a8907-1950-4e43-9a03-1740e78224ef.jpg
  - {from: 7, to: 7, label: pointing_up}  # 0a4bc2da-f5b3-48cd-8f0d-c61dbd08ba53.jpg
  - {from: 8, to: 8, label: pointing_up}  # 0a71a6e8-bb06-4ed0-a60b-c2a602fce261.jpg
  - {from: 9, to: 9, label: thumb_down}  # 0a787971-9377-4888-803f-aef21863ef7d.jpg
