description: >-
  The finger bits (finger_codes/finger_bits) steer the robot: an open hand stops, a thumbs-up goes, the index
  finger pointing sideways turns. The other codes (scroll, phone, peace, rock, attention)
  are recognised but move nothing.
deadman_timeout: 0.5
# The filter chosen from its curve (benchmarks/bench_filter_curve.py, docs/latency.md):
# 6 of the last 6 frames agree for 0.04 s, and answers under 0.6 count as nothing. A static
# command reaches the robot 6 frames after the hand shows it (p50 over 17 real instances,
# 25 fps) instead of 11 with the default 4 of 6 and 0.3 s, with no more false events on
# SFINGE3D's non-gesture motion and none on the street. Stops keep their fast path.
filter: {k: 6, n: 6, min_hold: 0.04, min_score: 0.6}
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  stop: stop
  ok_go: {linear: 0.25}
  attention_left: {angular: 0.7}    # index finger pointing to the operator's left
  attention_right: {angular: -0.7}  # ... and to the right
