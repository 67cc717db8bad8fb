name: book_3_4_case2_two_stage
description: >
  Book 3.4, case 2: the four-link vertical arm of Table 3.4 with joint 3 passive, from
  X(0) = [pi, pi/8, 0, pi/8] at rest to upright at rest under the book's reduced-order two-stage
  control (break joint 3: stage 1 folds joints 2 and 4 straight, then the reduced Pendubot swings
  up and an LQR balances it). `planner verify` runs the law with the book's gains and thresholds
  (verify.two_stage) and no plan. The book reports its switches at 13.32 s and 14.91 s and the
  balance at about 16 s; stage 1 is linear, and with gamma_4 = 0.41 joint 4 needs 51.7 s to come
  within rho_1k, rho_2k of rest (models/README.md), so the study runs 60 s. The file is for
  `planner verify`: its objective (minimum effort in the book's 16 s, no torque limit: the book
  sets none) only makes it a valid problem; the suite does not plan it (case 1's did not
  verify on the former default mesh).
source: book section 3.4, Table 3.4, case 2 (gains, thresholds and X(0) as printed)
robot:
  name: book_four_link_passive3
task:
  kind: swing_up
  initial: {q: [pi, pi/8, 0, pi/8], v: 0}
  final: {q: [0, 0, 0, 0], v: 0}
objective: {effort: 1.0}
horizon: {T: 16.0}
verify:
  controllers: [two_stage]
  cases: [nominal]
  duration: 60.0
  two_stage:
    gammas: {joint2: 1.7, joint4: 0.41}
    mu1: 0.05
    mu2: 195.0
    gamma_c: 83.0
    eta: 8271.0
    K: [-337.011, -337.034, -128.512, -82.206]
    rho_fold: [1.0e-5, 1.0e-5]
    rho_q: [pi/6, pi/6]
    rho_e: 0.5
