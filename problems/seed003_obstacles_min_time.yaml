name: seed003_obstacles_min_time
description: >
  Minimum-time rest-to-rest manoeuvre of the seed-003 arm (horizontal plane, joint 1 active with
  |tau1| <= 2 N m, joint 2 passive with its brake released) from q = [0, 0] to q = [pi/2, 0] among
  three discs. Without them the fastest motion (T* = 1.5223 s) folds link 2 and swings link 1
  past the base, either way round (two mirror-image optima of the same time); the disc 'sweep'
  blocks the straight joint-space path (the stretched arm turning through 135 deg), 'below' and
  'right' block the two folding optima (each enters one by 1.6 cm). Links are capsules of radius
  2 cm along their joint segments; the plan keeps 1 cm of clearance at every collocation point:
  T* = 1.6083 s.
source: seed 003, Table 1 (arm and task q0 = [0, 0] to qd = [90 deg, 0]); obstacles and torque limit chosen by planner (the seed gives none)
robot:
  name: seed003_arm
  joints: {joint1: {effort_limit: 2.0}}
task:
  kind: rest_to_rest
  initial: {q: [0, 0]}
  final: {q: [pi/2, 0]}
objective: {time: 1, effort: 1.0e-3}
horizon: {T: free}
scene:
  margin: 0.01
  link_radius: 0.02
  obstacles:
    - {type: circle, name: sweep, center: [-0.45, 0.45], radius: 0.06}
    - {type: circle, name: below, center: [0.025, -0.315], radius: 0.05}
    - {type: circle, name: right, center: [0.315, -0.025], radius: 0.05}
