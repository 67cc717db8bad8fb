name: book_3_1_pendubot_swing_up
description: >
  Time-optimal swing-up of the book's Table 3.1 Pendubot (the row as printed: see models/README.md
  for its inconsistency) from hanging down at rest to upright at rest, with joint 1 actuated
  and |tau1| <= 2 N m (the book sets no limit; 2 N m is below the 3.5 N m that gravity needs to
  hold the arm horizontal, so the optimum must pump), g = 9.8.
source: book Table 3.1 (Pendubot row); torque bound chosen by planner
robot:
  name: book_pendubot
  joints:
    joint1: {effort_limit: 2.0}
task:
  kind: swing_up
  initial: {q: [pi, 0], v: 0}
  final: {q: [0, 0], v: 0}
objective: {time: 1.0, effort: 1.0e-2}
horizon: {T: free, min: 1.0, max: 15.0, guess: 8.0}
transcription:
  method: radau
  degree: 3
  intervals: 100
  mesh_refinement: {tolerance: 5.0e-7}
# The straight line at the horizon guess converges to the optimum. The rewinding guess (its
# friction search, 4 s) ended Infeasible_Problem_Detected and the multistart around it converged
# 0 of 8 starts (18 s). The default random search converges 0 of 32 starts: the robot's horizon
# estimate is 2.23 s, and the range of horizons it tries ends at 4.44 s. The pipeline then falls
# back to the same straight line (46 s). A second round of starts with longer horizons (4.75 to
# 13.3 s) converges 7 of 32, but only to slower basins: 6.08 s after refinement.
initial_guess: {type: linear}
