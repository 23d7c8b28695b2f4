# Angles in degrees, the angle templates' convention (see wigwag/features/arm_angles.py), the person
# facing the camera. Right arm: down 180, straight out sideways 90, straight up 0; a straight
# elbow is 90, a forearm raised from an arm held out is 0 (pointing down: 180). The left arm
# mirrors it: down 0, out 90, up 180; forearm raised 180, pointing down 0.
# error is the tolerance; above 180 ignores the joint. Left and right are the operator's own.
description: >-
  Cyclist hand signals (table 3 of the joint-angle thesis, seed 000, docs/seeds.md). The arm not signalling hangs down.
gestures:
  - gesture_name: left
    meaning: turn left
    # Left arm straight out sideways.
    right_shoulder: {angle: 165, error: 45}
    left_shoulder: {angle: 90, error: 25}
    left_elbow: {angle: 90, error: 30}
  - gesture_name: left_alt
    meaning: steer left
    # Right upper arm out, forearm raised.
    right_shoulder: {angle: 90, error: 30}
    right_elbow: {angle: 0, error: 40}
    left_shoulder: {angle: 15, error: 45}
  - gesture_name: right
    meaning: turn right
    # Right arm straight out sideways.
    right_shoulder: {angle: 90, error: 25}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 15, error: 45}
  - gesture_name: right_alt
    meaning: steer right
    # Left upper arm out, forearm raised.
    right_shoulder: {angle: 165, error: 45}
    left_shoulder: {angle: 90, error: 30}
    left_elbow: {angle: 180, error: 40}
  - gesture_name: stop
    meaning: stop now
    # Left upper arm out, forearm pointing down.
    right_shoulder: {angle: 165, error: 45}
    left_shoulder: {angle: 90, error: 30}
    left_elbow: {angle: 0, error: 40}
  - gesture_name: stop
    meaning: stop now
    # The same with the right arm.
    right_shoulder: {angle: 90, error: 30}
    right_elbow: {angle: 180, error: 40}
    left_shoulder: {angle: 15, error: 45}
