# Angles in degrees, seed 000 convention (see wigwag/features/arm_angles.py), the person
# facing the camera. Right arm: down 180, straight out sideways 90, straight up 0; a straight
# elbow is 90, a forearm raised from an arm held out is 0 (pointing down: 180). The left arm
# mirrors it: down 0, out 90, up 180; forearm raised 180, pointing down 0.
# error is the tolerance; above 180 ignores the joint. Left and right are the operator's own.
description: >-
  Aircraft marshalling signals, as static poses (seed 000 table 2).
gestures:
  - gesture_name: forward
    meaning: drive forward
    # Both upper arms out, both forearms raised (the "come ahead" start pose).
    right_shoulder: {angle: 90, error: 35}
    right_elbow: {angle: 0, error: 40}
    left_shoulder: {angle: 90, error: 35}
    left_elbow: {angle: 180, error: 40}
  - gesture_name: left
    meaning: turn left
    # Left arm straight out sideways, right forearm raised.
    right_shoulder: {angle: 90, error: 35}
    right_elbow: {angle: 0, error: 40}
    left_shoulder: {angle: 90, error: 30}
    left_elbow: {angle: 90, error: 30}
  - gesture_name: right
    meaning: turn right
    # Right arm straight out sideways, left forearm raised.
    right_shoulder: {angle: 90, error: 30}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 90, error: 35}
    left_elbow: {angle: 180, error: 40}
  - gesture_name: stop
    meaning: stop now
    # Forearms crossed on the chest (seed 000 moved it there: crossings above the head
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
  - gesture_name: slow_down
    meaning: back up slowly
    # Both arms straight, down and out at about 45 degrees, palms down.
    right_shoulder: {angle: 135, error: 20}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 45, error: 20}
    left_elbow: {angle: 90, error: 30}
