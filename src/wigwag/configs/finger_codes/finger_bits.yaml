# The five-bit finger codes of Kapanzha et al. (seed 002, section 3.3; docs/seeds.md). A code is five digits, one per
# finger in the order thumb, index, middle, ring, pinky; 1 is open, 0 closed, so "10000"
# is a thumb up and "01100" two fingers. Quote every code: YAML reads an unquoted 01000 as
# a number. Codes not listed (a fist, 00000, among them) answer "nothing".
# rule: angles_3d decides open/closed by joint bend angles with MediaPipe's depth (a finger
# is open when nearly straight); angles by the same in the image plane; seed002 by the
# paper's own distances (tip to wrist against the hand width; the thumb by its own rule),
# which misreads a thumbs-up's curled index as open (11000, scroll) and a fist as 01100:
# finger_codes/finger_bits_literal is this table with rule: seed002. Figures: docs/hands.md.
# sides: true turns the gesture into <name>_left / <name>_right when the index fingertip
# is the hand's extreme point sideways; left and right are the operator's own.
# hand: left makes an entry the left hand's only, answered left:<name>; two_hands holds
# gestures made with both of the operator's hands (docs/two_hands.md). Both are on only
# when MediaPipe looks for two hands (--max-hands 2): a default run answers as before.
description: >-
  Static hand gestures from five open/closed finger bits (Kapanzha et al.'s codes).
rule: angles_3d
codes:
  - code: "11111"
    gesture: stop
    meaning: all fingers open
  - code: "10000"
    gesture: ok_go
    meaning: thumb up ("Ok, go!")
  - code: "11000"
    gesture: scroll
    meaning: thumb and index open
  - code: "10001"
    gesture: phone
    meaning: thumb and little finger open
  - code: "01000"
    gesture: attention
    meaning: index open; pointing sideways gives attention_left / attention_right (the seed's Left, Right)
    sides: true
  - code: "01100"
    gesture: peace
    meaning: index and middle open
  - code: "01001"
    gesture: rock
    meaning: index and little finger open
  - code: "00000"
    gesture: fist
    hand: left
    meaning: a left fist, answered left:fist (a right fist stays nothing)
two_hands:
  gestures:
    - gesture: both_thumbs_up
      left: ok_go
      right: ok_go
      meaning: a thumbs-up with each hand
    - gesture: wider
      left: peace
      right: peace
      apart: {min: 5}
      meaning: two peace signs more than 5 hand sizes apart
