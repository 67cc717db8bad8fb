name: nmpc_planar_paa
description: >
  Issue 6 (c), book 4.6: the planar PAA of Table 4.1 (horizontal plane, joint 1 passive) from rest
  at q = 0 (end point (0, 3) m) to rest with the end point at (1.7, -1.2) m. Online, every 0.1 s,
  NMPC plans the motion on the nominal model (20 steps of 0.1 s, |tau| <= 5 N m, terminal cost on
  the end-point error and the final velocity, IPOPT warm-started); a fast terminal sliding-mode controller
  (through collocated PFL) tracks its active-joint part at 1 kHz. Cases: nominal, the book_4_6
  set (masses and inertias off by 10 % in mixed directions plus uniform torque noise of 0.5 N m
  on joint 3 from 2 s to 8 s), and every +-10 % parameter case. Success: the end point within
  1e-3 m. The planning task below is the same motion as an offline OCP (for `planner solve`).
source: book section 4.6 (title only in the digest), Table 4.1, (4.102); issue 6
robot:
  name: planar_paa
task:
  kind: rest_to_rest
  initial: {q: [0, 0, 0], v: 0}
  final:
    v: 0
    end_effector: {frame: tip, position: [1.7, -1.2, free]}
objective: {effort: 1.0}
horizon: {T: 5.0}
transcription:
  method: radau
  degree: 5
  intervals: 40
  mesh_refinement: {tolerance: 5.0e-7}
initial_guess:
  type: multistart
  multistart: {starts: 8, arcs: 10, seed: 0}
verify:
  controllers: [nmpc_ftsm]
  nmpc_ftsm:
    horizon: 20
    dt: 0.1
    end_weight: 1.0e+4
    stage_weight: 10.0
    velocity_weight: 100.0
    R: 0.01
    u_max: 5.0
  ftsm: {alpha: 5.0, beta: 2.0, p: 0.6, k1: 10.0, k2: 5.0, r: 0.6}
  duration: 15.0
  success_tolerance: 1.0e-3
  cases: [nominal, book_4_6]
