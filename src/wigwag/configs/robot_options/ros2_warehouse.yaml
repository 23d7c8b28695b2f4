# A ROS 2 robot in a warehouse laid out as the simulator's `warehouse` world: the places
# A-H and the dock are named waypoints, so an automaton's or a macro's "go_to B" becomes a
# goal at B (a PoseStamped on goal_pose, in the map frame). Coordinates are metres in
# `map_frame`; here they are the `warehouse` world's own (wigwag show worlds/warehouse), so
# replace them with your map's. Use it by name:
#
#   wigwag macro run tour.txt --robot ros2 --robot-options ros2_warehouse
#
# or copy it (wigwag show robot_options/ros2_warehouse > robot.yaml) and edit.
namespace: /
waypoints:
  A: [1.25, 9.75]
  B: [8.25, 9.75]
  C: [16.25, 3.25]
  D: [17.75, 3.25]
  E: [18.25, 9.75]
  F: [3.25, 7.25]
  G: [17.25, 7.25]
  H: [6.25, 4.75]
  dock: [0.75, 0.75, 1.5708]  # x, y and the yaw to face (radians)
# Odometry within this distance (m) of a waypoint counts as arrived.
goal_tolerance: 0.25
# A goal not reached in 120 s fails, so a macro never waits for ever on a robot that is off.
goal_timeout: 120.0
# The arm's topic is opened at start, so the arm has discovered it before "pick_up D".
publishers:
  /control_arm: std_msgs/String
