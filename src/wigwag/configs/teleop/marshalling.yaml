description: Marshalling signals steer a small mobile robot (requirement 5 of the joint-angle thesis, seed 000, docs/seeds.md).
# Seconds without a mapped gesture before the robot is sent one zero command.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  forward: {linear: 0.3}
  left: {angular: 0.8}          # turn left on the spot
  right: {angular: -0.8}        # turn right on the spot
  slow_down: {linear: -0.15}    # the thesis: "Slow down (or Backward)"
  stop: stop
