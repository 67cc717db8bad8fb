name: book_4_3_planar_paa
description: >
  Book 4.3: the planar PAA of Table 4.1 (joint 1 passive) from rest at q = 0 (end point
  (0, 3) m) to rest with the end point at (1.7, -1.2) m, all active joints moving at once (the book
  moves them in two stages). Minimum time under 90 % of the staged controller's own peak torques
  (7.81 and 1.90 N m; book: "less than 5 N m"; the book sets no limit): |tau2| <= 7.03 N m,
  |tau3| <= 1.71 N m, so that the TVLQR that tracks the plan, saturated at the staged method's
  peaks, has 10 % of torque left for feedback. (The PAA is not integrable: an error in q1 left at
  the end of the plan cannot be corrected at rest, so the tracking must not saturate.) The
  passive-path guesses try both stage orders at four horizons; the pipeline screens them on a
  coarse mesh (T* = 1.562 s, reached from two of the eight starts).
source: book section 4.3, Table 4.1, (4.102)
robot:
  name: planar_paa
  joints:
    joint2: {effort_limit: 7.03}
    joint3: {effort_limit: 1.71}
task:
  kind: rest_to_rest
  initial: {q: [0, 0, 0], v: 0}
  final:
    v: 0
    end_effector: {frame: tip, position: [1.7, -1.2, free]}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free, min: 0.5, max: 20.0, guess: 4.0}
transcription:
  method: radau
  degree: 5
  intervals: 60
  # the refinement at the file's own degree, residual only: the README's closed-loop figures were
  # measured on its mesh (7.12 N m of TVLQR peak, 7.28 on the default's mesh: the saturated TVLQR's peak follows the control's steps)
  mesh_refinement: {tolerance: 5.0e-7, max_intervals: 1500, degree: 5, cost_tolerance: null}
initial_guess: {type: passive_path}
continuation: {effort_weights: [0.01]}
verify:
  controllers: [tvlqr]
  tvlqr: {Q: [1000, 1000, 1000, 100, 100, 100], R: 0.01}
  cases: [nominal]
