# Angles in degrees, the angle templates' convention (see wigwag/features/arm_angles.py), the person
# facing the camera. Right arm: down 180, straight out sideways 90, straight up 0; a straight
# elbow is 90, a forearm raised from an arm held out is 0 (pointing down: 180). The left arm
# mirrors it: down 0, out 90, up 180; forearm raised 180, pointing down 0.
# error is the tolerance; above 180 ignores the joint. Left and right are the operator's own.
description: >-
  Aircraft marshalling signals, as static poses (table 2 of the joint-angle thesis, seed 000, docs/seeds.md).
gestures:
  - gesture_name: forward
    meaning: drive forward
    # Both upper arms out, both forearms raised (the "come ahead" start pose).
    right_shoulder: {angle: 90, error: 35}
    right_elbow: {angle: 0, error: 40}
    left_shoulder: {angle: 90, error: 35}
    left_elbow: {angle: 180, error: 40}
  - gesture_name: forward
    meaning: drive forward
    # The beckon as marshallers really give it: upper arms 20-70 degrees below the
    # horizontal, forearms up (from 35 degrees outward to 25 inward of vertical).
    right_shoulder: {angle: 135, error: 25}
    right_elbow: {angle: 330, error: 45}
    left_shoulder: {angle: 45, error: 25}
    left_elbow: {angle: 210, error: 45}
  - gesture_name: left
    meaning: turn left
    # Left arm straight out sideways, right forearm raised.
    right_shoulder: {angle: 90, error: 35}
    right_elbow: {angle: 0, error: 40}
    left_shoulder: {angle: 90, error: 30}
    left_elbow: {angle: 90, error: 30}
  - gesture_name: left
    meaning: turn left
    # Looser, as people give it: the left arm out anywhere from 40 below to 40 above the
    # horizontal and not quite straight; the right hand beckons low (as in forward).
    right_shoulder: {angle: 135, error: 25}
    right_elbow: {angle: 330, error: 45}
    left_shoulder: {angle: 90, error: 40}
    left_elbow: {angle: 90, error: 35}
  - gesture_name: right
    meaning: turn right
    # Right arm straight out sideways, left forearm raised.
    right_shoulder: {angle: 90, error: 30}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 90, error: 35}
    left_elbow: {angle: 180, error: 40}
  - gesture_name: right
    meaning: turn right
    # The mirror of the looser left: the right arm out, the left hand beckoning low.
    right_shoulder: {angle: 90, error: 40}
    right_elbow: {angle: 90, error: 35}
    left_shoulder: {angle: 45, error: 25}
    left_elbow: {angle: 210, error: 45}
  - gesture_name: stop
    meaning: stop now
    # Forearms crossed on the chest (the thesis moved it there: crossings above the head
    # are hard for pose estimators).
    right_shoulder: {angle: 170, error: 30}
    right_elbow: {angle: 210, error: 40}
    left_shoulder: {angle: 10, error: 30}
    left_elbow: {angle: 330, error: 40}
  - gesture_name: stop
    meaning: stop now
    # Forearms crossed above the head. The elbows must bend past the point where the
    # hands would merely meet, or hands joined overhead (a yoga "tree") would count.
    right_shoulder: {angle: 30, error: 30}
    right_elbow: {angle: 335, error: 30}
    left_shoulder: {angle: 150, error: 30}
    left_elbow: {angle: 205, error: 30}
  - gesture_name: stop
    meaning: stop now
    # Forearms crossed high with the elbows bent, as marshallers cross their wands: upper
    # arms 10-60 degrees above the horizontal, forearms 20-80 degrees past vertical inward.
    right_shoulder: {angle: 55, error: 25}
    right_elbow: {angle: 345, error: 45}
    left_shoulder: {angle: 125, error: 25}
    left_elbow: {angle: 195, error: 45}
  - gesture_name: slow_down
    meaning: back up slowly
    # Both arms straight, down and out at about 45 degrees, palms down.
    right_shoulder: {angle: 135, error: 20}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 45, error: 20}
    left_elbow: {angle: 90, error: 30}
