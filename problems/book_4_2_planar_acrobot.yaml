name: book_4_2_planar_acrobot
description: >
  Book 4.2: the planar Acrobot (horizontal plane, joint 1 passive) from rest at q = [0, 0] to
  rest at the target of the integer enumeration (4.48)-(4.51) for the wanted angles
  [q1d, q2d] = [4.284 (the printed -4.284 is a sign error), 1.54] rad: n1 = -1, n2 = 2, so
  q = [-1.99917, 14.10637] rad. Minimum time under 90 % of the book's staged controller's own
  peak torque 2.883 N m (the book sets no limit): |tau2| <= 2.595 N m, so that the TVLQR that
  tracks the plan, saturated at the staged peak, has 10 % of torque left for feedback. The final q1 is left free: from rest the
  planar Acrobot's angle constraint (4.15) is holonomic, so q2(T) = 14.10637 rad fixes q1(T) =
  -1.99917 rad; constraining both would make the end conditions linearly dependent (no
  constraint qualification) and the NLP ill-posed.
source: book section 4.2, (4.61)-(4.63)
robot:
  name: planar_acrobot
  joints:
    joint2: {effort_limit: 2.595}
task:
  kind: rest_to_rest
  initial: {q: [0, 0], v: 0}
  final: {q: [free, 14.106370614359172], v: 0}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free, min: 0.5, max: 20.0, guess: 3.0}
transcription:
  method: radau
  degree: 5
  intervals: 60
  # the refinement at the file's own degree, residual only: the README's closed-loop figures were
  # measured on its mesh (2.70 N m of TVLQR peak, 2.73 on the default's 109 intervals of degree 7: the saturated TVLQR's peak follows the control's steps)
  mesh_refinement: {tolerance: 5.0e-7, max_intervals: 1500, degree: 5, cost_tolerance: null}
initial_guess: {type: passive_path}
verify:
  controllers: [tvlqr]
  tvlqr: {Q: [1000, 1000, 100, 100], R: 0.01}
  cases: [nominal]
