description: >-
  The canned hand set (--hands canned) steers the robot: an open palm stops (the hand
  people hold up to halt something, and the shape the model answers most broadly: any
  open hand, four fingers included), a thumb up goes forward, a thumb down backs off
  slowly, the index pointing up creeps forward. A closed fist, victory, i_love_you and
  three are recognised but move nothing; with no gesture the deadman stops the robot.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  open_palm: stop
  thumb_up: {linear: 0.25}
  thumb_down: {linear: -0.15}
  pointing_up: {linear: 0.1}
