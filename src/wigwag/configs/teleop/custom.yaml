description: The custom set drives forward, backward and turns (table 5 of the joint-angle thesis, seed 000, docs/seeds.md).
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  forward: {linear: 0.3}
  backward: {linear: -0.2}
  left: {angular: 0.8}
  right: {angular: -0.8}
  stop: stop
