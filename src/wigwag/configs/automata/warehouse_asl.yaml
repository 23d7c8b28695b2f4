# The warehouse automaton spelled with static ASL letters only: the same automaton as
# warehouse.yaml, for a hand classifier that knows the sign-language alphabet and no
# dynamic gestures. Three letters stand for the commands:
#
#   Y  (thumb and little finger out)  means  "go to"
#   L  (thumb and index finger out)   means  "pick up"
#   W  (three fingers spread)         means  "drop down"
#   I  (little finger up)             means  "stop", at any moment
#
# so Y, B, L, D, Y, C, W is the seed's "go to B, pick up D, go to C, drop down". Those four
# letters can therefore not name places; the warehouse world's places are A-H. Without I
# the letters would have no way to stop the robot during a drive (wigwag run refuses such
# a pairing); I is one of the letters whose shape no other letter shares.
# Everything else reads as in warehouse.yaml (see its comments).

description: The warehouse automaton in static ASL letters - Y go to, L pick up, W drop down, I stop.

# Where every session starts.
initial_state: q0

# Seconds after an accepted gesture before the next one is taken, so that you have time to
# change your hand. The seed found four seconds comfortable.
cooldown: 4.0

# Gestures that work at any moment, whatever the state.
always:
  stop: stop       # the robot halts at once
  cancel: cancel   # the running task is abandoned and the robot goes back one step

# A recognised gesture name (left) stands for an automaton symbol (right).
aliases:
  Y: go_to
  L: pick_up
  W: drop_down
  I: stop

transitions:
  # "pick up", then the parcel's letter: the arm picks that parcel up.
  - from: q0
    to: q1
    with: pick_up
    action: none
  - from: q1
    to: q3
    with: A-Z
    action:
      type: send_message
      message:
        type: std_msgs.msg.String   # a plain text message ...
        topic: /control_arm         # ... to the arm's controller
        fields:
          data: pick_up $with       # e.g. "pick_up D"

  # "go to", then a letter, without a parcel: the robot drives to that place.
  - from: q0
    to: q2
    with: go_to
    action: none
  - from: q2
    to: q0
    with: A-Z
    action:
      type: set_navigation_goal
      coordinate: $with             # the place named by the letter, e.g. B

  # With a parcel on board: "drop down" puts it down ...
  - from: q3
    to: q0
    with: drop_down
    action:
      type: send_message
      message:
        type: std_msgs.msg.String
        topic: /control_arm
        fields:
          data: drop_down

  # ... and "go to", then a letter, drives there with the parcel.
  - from: q3
    to: q4
    with: go_to
    action: none
  - from: q4
    to: q3
    with: A-Z
    action:
      type: set_navigation_goal
      coordinate: $with
