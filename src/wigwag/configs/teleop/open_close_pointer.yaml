description: >-
  Kazuhito's Open / Close / Pointer (--hands open_close_pointer): pointing drives forward
  slowly; an open hand or a fist stops. The open palm held out is the halt signal people
  make without thinking, and the raised fist is the "freeze" hand signal; with both on stop,
  the model's common confusions (Open and Close for each other, Pointer taken for Close)
  stop the robot instead of moving it. Any other hand is nothing, and the deadman stops
  the robot half a second after the last Pointer.
deadman_timeout: 0.5
# The stop gestures fire on 2 frames of the window, with no hold, and win any tie, as the
# gesture named stop does in the default filter. Answers under 0.8 count as nothing: a
# relaxed, half-open hand rising into view (media/videos/open_hand.mp4) was named Pointer
# at 0.51-0.93 for 1.3 s and drove the robot; 95% of Kazuhito's held-out Pointer frames
# named right score 0.85 or more. A stop scored under 0.8 still stops, by the deadman.
# The votes, hold and fast path are chosen from this set's curve
# (benchmarks/bench_filter_curve.py, docs/latency.md), its floor of 0.8 kept. A Pointer
# named at 0.999 or more on 5 frames in a row is an event at once (the fast path); a less
# certain one needs 12 of the last 12 frames and 0.3 s. A Pointer then moves the robot 4
# frames after it is shown (4 real photos held, 25 fps) instead of 11, with fewer false
# events between SFINGE3D's gestures than the default and no false motion there at 20 or
# 30 fps; at 0.99, or on fewer frames, the hand motion there drives the robot.
filter:
  {k: 12, n: 12, min_hold: 0.3, immediate: [Open, Close], priority: [Open, Close], min_score: 0.8,
   sure_frames: 5, sure_score: 0.999}
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Open: stop
  Close: stop
  Pointer: {linear: 0.2}
