# A whole pipeline (wigwag run --config camera_marshalling): camera 0 through MediaPipe
# Pose, the marshalling arm signals, the simulator. Any flag given with --config overrides
# one field; --print-config shows every field with its default.
source:
  source: "0"
recognizer:
  gestures: marshalling
robot:
  robot: sim
