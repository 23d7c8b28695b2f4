# The warehouse robot of Ferrati's thesis (seed 001, docs/seeds.md; section 4.1.2 and appendix B.1), in wigwag's YAML form.
#
# How to read this file
# ---------------------
# The robot does not obey single gestures: it waits for short *sequences*, such as
# "go to", then the letter of a place. A "state" is how far into a sequence the robot is.
# Each "transition" below says: when the robot is in state `from` and sees the gesture
# `with`, it moves on to state `to` and carries out `action` (`none` means nothing is sent
# yet). A gesture that no transition of the current state expects is refused, and the
# screen says why and which gestures would be accepted.
#
# The states:
#   q0  the robot carries no parcel and waits for a command
#   q1  you showed "pick up": the robot waits for the parcel's letter
#   q2  you showed "go to" (no parcel on board): the robot waits for the place's letter
#   q3  the robot carries a parcel
#   q4  you showed "go to" with a parcel on board: the robot waits for the place's letter
#
# Letters: `A-Z` stands for any letter from A to Z, shown in the sign-language alphabet;
# small or capital makes no difference. Where an action says `$with`, the letter you
# showed takes its place: "pick_up $with" after the letter D sends "pick_up D".
#
# While the robot drives somewhere or the arm works, it waits for that to finish before it
# takes the next gesture. If the task fails, the robot goes back one step (for example it
# waits for a letter again) so that you can try another.

description: A warehouse robot - go to a lettered place, pick up and drop down parcels.

# Where every session starts.
initial_state: q0

# Seconds after an accepted gesture before the next one is taken, so that you have time to
# change your hand. The seed found four seconds comfortable.
cooldown: 4.0

# Gestures that work at any moment, whatever the state.
always:
  stop: stop       # the robot halts at once
  cancel: cancel   # the running task is abandoned and the robot goes back one step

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
