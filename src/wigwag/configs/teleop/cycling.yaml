description: Cyclist signals; the alternates steer while driving on (requirement 5 of the joint-angle thesis, seed 000, docs/seeds.md).
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  left: {angular: 0.8}                    # turn left on the spot
  right: {angular: -0.8}                  # turn right on the spot
  left_alt: {linear: 0.25, angular: 0.5}  # steer left
  right_alt: {linear: 0.25, angular: -0.5}  # steer right
  stop: stop
