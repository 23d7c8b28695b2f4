description: >-
  For the shipped hand model hand27 (the 27 shapes of pose-classification-kit): an open
  palm held up (Stop) stops, a thumb up (Super) drives forward, a thumb down (Dislike)
  backs off slowly. Its other 24 shapes are recognised but move nothing.
deadman_timeout: 0.5
# The filter chosen for this set from its curve (benchmarks/bench_filter_curve.py,
# docs/latency.md): 3 of the last 3 frames for 0.2 s. A Dislike moves the robot 8 frames
# after it is shown (p50, 4 real photos held, 25 fps) instead of 11.5 with the default
# 4 of 6 and 0.3 s, with no more false events between SFINGE3D's gestures. Stops keep
# their fast path.
filter: {k: 3, n: 3, min_hold: 0.2}
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Stop: stop
  Super: {linear: 0.25}
  Dislike: {linear: -0.15}
