name: book_3_4_case1_two_stage
description: >
  Book 3.4, case 1: the four-link vertical arm of Table 3.4 with joint 1 passive, from
  X(0) = [pi, 0, pi/8, pi/8] at rest to upright at rest under the book's reduced-order two-stage
  control (break joint 2: stage 1 folds joints 3 and 4 straight, then the reduced Acrobot swings
  up and an LQR balances it). `planner verify` runs the law with the book's gains and thresholds
  (verify.two_stage) and no plan. The book reports its switches at 14.42 s and 19.85 s and the
  balance at about 22 s; in our closed loop stage 2 starts at 18.1 s (stage 1 is linear, so this
  follows from gamma_k and rho_1k, rho_2k) and the attractive area is not reached
  (models/README.md). The file is for `planner verify`: its objective (minimum effort in the
  book's 22 s, no torque limit: the book sets none) only makes it a valid problem. `planner solve`
  of it did not verify on the former default of 60 intervals (a passive residual of 935 N m that
  the refinement did not lower within a 240 s budget); on the mesh now derived from the horizon
  (20 intervals per period of the arm) it is not measured, and the suite does not plan it.
source: book section 3.4, Table 3.4, case 1 (gains, thresholds and X(0) as printed)
robot:
  name: book_four_link_passive1
task:
  kind: swing_up
  initial: {q: [pi, 0, pi/8, pi/8], v: 0}
  final: {q: [0, 0, 0, 0], v: 0}
objective: {effort: 1.0}
horizon: {T: 22.0}
verify:
  controllers: [two_stage]
  cases: [nominal]
  duration: 30.0
  two_stage:
    gammas: {joint3: 2.25, joint4: 1.58}
    mu1: 0.28
    mu2: 20.0
    gamma_c: 118.0
    eta: 32642.0
    break_joint: joint2
    K: [-631.179, -313.731, -183.149, -104.573]
    rho_fold: [1.0e-5, 1.0e-5]
    rho_q: [pi/6, pi/6]
    rho_e: 0.5
