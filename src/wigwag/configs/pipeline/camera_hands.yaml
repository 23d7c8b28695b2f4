# Hands instead of arms (wigwag run --config camera_hands): camera 0 seen as a selfie view
# through MediaPipe Hands, the finger_bits finger codes (thumbs-up drives, open hand stops),
# the simulator.
source:
  source: "0"
estimator:
  mirrored: true
recognizer:
  hands: finger_bits
robot:
  robot: sim
