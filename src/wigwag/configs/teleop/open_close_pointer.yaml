description: >-
  Kazuhito's Open / Close / Pointer (--hands open_close_pointer): pointing drives forward
  slowly; an open hand or a fist stops. The open palm held out is the halt signal people
  make without thinking, and the raised fist is the "freeze" hand signal; with both on stop,
  the model's common confusions (Open and Close for each other, Pointer taken for Close)
  stop the robot instead of moving it. Any other hand is nothing, and the deadman stops
  the robot half a second after the last Pointer.
deadman_timeout: 0.5
# The stop gestures fire on 2 frames of the window, with no hold, and win any tie, as the
# gesture named stop does in the default filter.
filter: {immediate: [Open, Close], priority: [Open, Close]}
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Open: stop
  Close: stop
  Pointer: {linear: 0.2}
