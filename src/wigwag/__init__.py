"""wigwag: command a robot with hand and arm gestures."""

from wigwag.image_limits import limit_opencv_decoding

__version__ = "0.1.0"

# Before anything loads cv2, which reads its decoders' limits once (see wigwag.image_limits).
limit_opencv_decoding()
