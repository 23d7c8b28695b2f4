# The five-bit finger codes of Kapanzha et al. (seed 002, section 3.3; docs/seeds.md) read
# by the paper's own rule as written: the table of finger_codes/finger_bits with
# rule: seed002 instead of angles_3d.
# A finger (index..little) is open when its tip is further from the wrist than the hand
# width (index PIP to little PIP); the thumb when its tip is further from the middle
# finger's PIP than from its own MCP. On real photos and videos by others this reads a
# thumbs-up's curled index as open (11000, scroll) and a fist as 01100 (peace); the
# figures are in docs/hands.md. Codes not listed answer "nothing"; quote every code.
# The per-hand entry and two_hands are finger_bits', on only with --max-hands 2.
description: >-
  Static hand gestures from five open/closed finger bits, by Kapanzha et al.'s own rule.
rule: seed002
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
