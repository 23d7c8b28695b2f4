# Angles in degrees, the angle templates' convention (see wigwag/features/arm_angles.py), the person
# facing the camera. Right arm: down 180, straight out sideways 90, straight up 0; a straight
# elbow is 90, a forearm raised from an arm held out is 0 (pointing down: 180). The left arm
# mirrors it: down 0, out 90, up 180; forearm raised 180, pointing down 0.
# error is the tolerance; above 180 ignores the joint. Left and right are the operator's own.
description: >-
  wigwag's custom set (after table 5 of the joint-angle thesis, seed 000, docs/seeds.md): straight arms only, so a pose estimator
  never has to resolve crossed limbs.
gestures:
  - gesture_name: left
    meaning: turn left
    # Left arm straight out sideways, right arm down.
    right_shoulder: {angle: 165, error: 35}
    right_elbow: {angle: 90, error: 45}
    left_shoulder: {angle: 90, error: 25}
    left_elbow: {angle: 90, error: 30}
  - gesture_name: right
    meaning: turn right
    # Right arm straight out sideways, left arm down.
    right_shoulder: {angle: 90, error: 25}
    right_elbow: {angle: 90, error: 30}
    left_shoulder: {angle: 15, error: 35}
    left_elbow: {angle: 90, error: 45}
  - gesture_name: stop
    meaning: stop now
    # Both arms straight out sideways (a T).
    right_shoulder: {angle: 90, error: 30}
    right_elbow: {angle: 90, error: 35}
    left_shoulder: {angle: 90, error: 30}
    left_elbow: {angle: 90, error: 30}
  - gesture_name: forward
    meaning: drive forward
    # Right arm raised, left arm down.
    right_shoulder: {angle: 10, error: 35}
    right_elbow: {angle: 90, error: 40}
    left_shoulder: {angle: 15, error: 35}
  - gesture_name: backward
    meaning: drive backward
    # Left arm raised, right arm down.
    right_shoulder: {angle: 165, error: 35}
    left_shoulder: {angle: 170, error: 35}
    left_elbow: {angle: 90, error: 40}
