description: >-
  Used when the gesture set has no profile of its own (the joint-angle thesis' own gestures.yaml, say):
  the common gesture names, each with a conservative speed.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  forward: {linear: 0.25}
  backward: {linear: -0.15}
  slow_down: {linear: -0.15}
  left: {angular: 0.7}
  right: {angular: -0.7}
  steer_left: {linear: 0.2, angular: 0.5}
  steer_right: {linear: 0.2, angular: -0.5}
  stop: stop
