name: seed001_ppr_min_time
description: >
  Minimum-time rest-to-rest manoeuvre of seed 001's PPR arm (horizontal plane; joints 1 and 2
  actuated prismatic carriages along x and y, joint 3 a passive revolute joint) from
  (x, y, theta) = (0, 0, pi/4) to (2, 2, pi/6) with |F1|, |F2| <= 1 N: the task of the seed's
  geometric-phase method, which finishes after 11.95 s (planner.control.GeometricPhasePPR).
source: >
  seed 001, sections 2.2 and 3.3 (robot, task); the force bound of 1 N is the issue's (the seed
  bounds the chained-form inputs, not the forces)
robot:
  name: seed001_ppr
  all_joints: {effort_limit: 1.0}
task:
  kind: rest_to_rest
  initial: {q: [0, 0, pi/4], v: 0}
  final: {q: [2, 2, pi/6], v: 0}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free}
verify:
  # the plan at 80 % of the force bound, tracked by TVLQR (its default weights: 100 on every
  # position, 10 on every velocity), nominal and with every mass and inertia +-10 %
  controllers: [tvlqr]
  plan_torque_fraction: 0.8
  cases: [nominal, params_10]
  # `planner verify --controllers geometric_phase`: the seed's method within the same 1 N (its
  # forces scale with its gain: 2.598 N at the seed's gain 1), 30 s from the task's start
  geometric_phase: {gain: 0.38}
