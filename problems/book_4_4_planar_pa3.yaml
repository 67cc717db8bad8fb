name: book_4_4_planar_pa3
description: >
  Book 4.4 (n = 4): a planar PA^3 (joint 1 passive; four uniform 1 kg, 0.75 m rods, the planner's
  choice: the book's numbers are not in the source) from rest at q = 0 to rest with the end point
  at (-0.5, 1.8) m, all active joints moving at once (the book moves joints 2 and 3 in stage 1,
  joint 4 in stage 2). Minimum time under 90 % of the two-stage controller's own peak torques
  (0.1377, 0.2848, 0.1812 N m with the switching tolerance 1e-4).
source: "book section 4.4 (robot and target chosen by planner)"
robot:
  name: planar_pa3
  joints:
    joint2: {effort_limit: 0.124}
    joint3: {effort_limit: 0.256}
    joint4: {effort_limit: 0.163}
task:
  kind: rest_to_rest
  initial: {q: [0, 0, 0, 0], v: 0}
  final:
    v: 0
    end_effector: {frame: tip, position: [-0.5, 1.8, free]}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free, min: 1.0, max: 40.0, guess: 8.0}
transcription:
  method: radau
  degree: 5
  intervals: 60
  mesh_refinement: {tolerance: 5.0e-7, max_intervals: 1500}
initial_guess:
  type: passive_path
  passive_path: {stages: [[joint3], [joint4]]}
continuation: {effort_weights: [0.01]}
verify:
  controllers: [tvlqr]
  tvlqr: {Q: [1000, 1000, 1000, 1000, 100, 100, 100, 100], R: 0.01}
  cases: [nominal]
