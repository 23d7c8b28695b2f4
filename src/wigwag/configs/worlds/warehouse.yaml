# A small warehouse after the test world of Ferrati's thesis (seed 001, docs/seeds.md), AWS
# RoboMaker's small warehouse: three rows of shelves, aisles between them, a packing area
# in the south-east and a charging dock in the south-west. Letters are the positions the operator spells with ASL letters.
#
# The seed's run (section 4.3.4) is "go to B, pick up D, go to C, drop down": parcel D
# waits on the floor at B, in the northern aisle, and C is the packing table's drop-off.
# The seed's macro_test.txt is "pick up A, go to B, drop down", from where the robot
# starts: parcel A waits at the charging dock.
description: A small warehouse - shelves, lettered positions A-H, parcels A, D, K and M
resolution: 0.5  # metres per character: the hall is 20 m x 11 m
rows: |
  ########################################
  #......................................#
  #.A.............B...................E..#
  #......................................#
  #..##########..##########..#########...#
  #..##########..##########..#########...#
  #......................................#
  #.....F...........................G....#
  #......................................#
  #..##########..##########..#########...#
  #..##########..##########..#########...#
  #......................................#
  #...........H..........................#
  #......................................#
  #..##########..##########......######..#
  #..##########..##########......#C..D#..#
  #..............................#....#..#
  #..............................##..##..#
  #......................................#
  #..##..................................#
  #..##..................................#
  ########################################
waypoints:
  dock: [0.75, 0.75, 1.5708]  # charging dock, facing north
parcels:
  A: dock        # the seed's macro_test.txt picks it up where the robot starts
  D: B           # the seed's parcel, waiting at B
  K: E
  M: [9.0, 2.75]  # fallen off a shelf into the southern aisle
start: dock
robot_radius: 0.2
reach: 0.6
known: true
