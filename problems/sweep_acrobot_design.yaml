# A sweep file (planner sweep), not a problem file: T* of Spong's Acrobot (problems/
# spong_acrobot_min_time.yaml, the full pipeline at every point) against the torque limit of the
# actuated elbow and the length of the second link (a factor on the book's 2 m link: its joint
# origins and centre of mass times the factor, its inertia about the centre of mass times the
# factor squared, its mass unchanged). 10 x 10 = 100 points, each under a 120 s budget.
#
#   planner sweep problems/sweep_acrobot_design.yaml                      # a LocalCluster
#   planner sweep problems/sweep_acrobot_design.yaml --scheduler tcp://HOST:8786
#   planner sweep problems/sweep_acrobot_design.yaml --resume             # after an interruption
name: acrobot_design
description: >
  Time-optimal swing-up of Spong's Acrobot against |tau2| <= 4 ... 13 N m and the second link's
  length from 0.6 to 1.5 times the book's (1.2 m to 3 m).
problem: spong_acrobot_min_time.yaml
grid:
  robot.joints.joint2.effort_limit: [4, 5, 6, 7, 8, 9, 10, 11, 12, 13]
  robot.scale.link2.length: [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
time_budget: 120
trajectories: false
