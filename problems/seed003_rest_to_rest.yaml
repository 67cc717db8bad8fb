name: seed003_rest_to_rest
description: >
  Minimum-effort rest-to-rest manoeuvre of the seed-003 arm (horizontal plane, joint 1 active,
  joint 2 passive with its brake released) from q = [0, 0] to q = [pi/2, 0] in T = 2 s: the
  passive link must end where it started, relative to link 1, and at rest. The global search of
  random paths finds cost 1.297; the straight-line guess alone stops in a local optimum of 9.72.
source: seed 003, Table 1 (task q0 = [0, 0] to qd = [90 deg, 0]); horizon chosen by planner
robot:
  name: seed003_arm
task:
  kind: rest_to_rest
  initial: {q: [0, 0], v: 0}
  final: {q: [pi/2, 0], v: 0}
objective: effort
horizon: {T: 2.0}
transcription:
  method: radau
  degree: 3
  intervals: 100
  mesh_refinement: {tolerance: 5.0e-7}
initial_guess:
  type: random
