name: seed002_reorientation
description: >
  Minimum-effort rest-to-rest reorientation of the seed-002 3R arm (horizontal plane, joints 1
  and 2 active, joint 3 passive): link 3 turns from 90 deg to 0 deg (its absolute angle from +x,
  phi = q1 + q2 + q3 + pi/2) in T = 10 s while the passive joint starts and ends at
  (x, y) = (0.5, 1.0) m. The seed's own flatness plan of this task turns the link by +270 deg
  (planner.tasks.flatness.seed002_plan); here q1 and q2 come back to the same elbow branch and
  q3 ends at q3(0) - pi/2, so the link turns by -90 deg.
source: >
  seed 002 (24)-(25) and Table 1; joint limits, torque limits and the elbow branch are planner's
  choice (the seed gives none)
robot:
  name: seed002_3r
  all_joints: {velocity_limit: 1.0}
  joints:
    joint1: {effort_limit: 1.0, position_limits: [-pi, pi]}
    # the elbow branch sin q2 > 0, away from the stretched (q2 = 0) and folded (q2 = pi) arm
    joint2: {effort_limit: 1.0, position_limits: [10 deg, 170 deg]}
    # a passive joint with half a turn of travel either way
    joint3: {position_limits: [-pi, pi]}
task:
  kind: rest_to_rest
  # inverse kinematics of the passive joint at (0.5, 1.0) m on the branch sin q2 > 0:
  #   q2 = acos(-13/18), q1 = atan(2) - q2/2 - pi/2, and phi = 90 deg gives q3 = pi/2 - atan(2) - q2/2
  initial:
    q: [-1.652550687596787, 2.3778061571919618, -0.7252554695951747]
    v: 0
  final:
    # q1 and q2 follow from the end-effector condition on the branch the bounds select (the
    # bounds' midpoints are the inverse-kinematics values, the end point of the linear guess);
    # q3 = -0.7252554695951747 - pi/2 puts link 3 at phi = 0 deg, -90 deg from the start
    q:
      joint1: {min: -1.902550687596787, max: -1.402550687596787}
      joint2: {min: 2.1278061571919618, max: 2.6278061571919618}
      joint3: -2.2960517963900715
    v: 0
    end_effector: {frame: joint3, position: [0.5, 1.0, free]}
objective: effort
horizon: {T: 10.0}
transcription:
  method: radau
  degree: 3
  intervals: 100
  mesh_refinement: {tolerance: 5.0e-7}
initial_guess:
  type: linear
