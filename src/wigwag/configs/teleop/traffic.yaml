description: >-
  Traffic-officer signals (the shipped traffic model) for a robot that faces the officer:
  the stop signals meant for it stop it, the turn signals turn it on the spot. BackStop
  (stopping the traffic behind the officer) is not meant for it and moves nothing; the set
  has no signal to come forward (the marshalling set has).
# Seconds without a mapped gesture before the robot is sent one zero command.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Traffic_AllStop: stop
  Traffic_FrontStop: stop         # the robot is the traffic in front of the officer
  Traffic_BackFrontStop: stop
  Traffic_LeftTurn: {angular: 0.8}    # turn left on the spot
  Traffic_RightTurn: {angular: -0.8}  # turn right on the spot
