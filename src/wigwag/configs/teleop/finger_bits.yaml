description: >-
  The finger bits (finger_codes/finger_bits) steer the robot: an open hand stops, a thumbs-up goes, the index
  finger pointing sideways turns; with --max-hands 2 a left fist backs up and two thumbs-up go
  faster. The other codes (scroll, phone, peace, rock, attention; wider with two hands) are
  recognised but move nothing.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  stop: stop
  ok_go: {linear: 0.25}
  attention_left: {angular: 0.7}    # index finger pointing to the operator's left
  attention_right: {angular: -0.7}  # ... and to the right
  left:fist: {linear: -0.15}        # --max-hands 2 only: the left hand's fist backs up slowly
  both_thumbs_up: {linear: 0.4}     # --max-hands 2 only: a thumbs-up with each hand goes faster
