description: >-
  For the shipped hand model hand27 (the 27 shapes of pose-classification-kit): an open
  palm held up (Stop) stops, a thumb up (Super) drives forward, a thumb down (Dislike)
  backs off slowly. Its other 24 shapes are recognised but move nothing.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Stop: stop
  Super: {linear: 0.25}
  Dislike: {linear: -0.15}
