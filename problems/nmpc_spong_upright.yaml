name: nmpc_spong_upright
description: >
  Issue 6 (b): NMPC stabilization of Spong's Acrobot (|tau2| <= 8 N m, damping 0.1 N m s/rad) at
  the upright equilibrium from perturbed states, nominally and in every +-10 % parameter case.
  The NMPC holds task.final (25 steps of 20 ms, LQR terminal cost, code-generated sqpmethod RTI).
  The planning task is a rest-to-rest recovery from q = (0.1, -0.1) rad at rest in 2 s.
source: issue 6
robot:
  name: spong_acrobot
  all_joints: {damping: 0.1}
  joints:
    joint2: {effort_limit: 8.0}
task:
  kind: rest_to_rest
  initial: {q: [0.1, -0.1], v: 0}
  final: {q: [0, 0], v: 0}
objective: {effort: 1.0}
horizon: {T: 2.0}
transcription:
  method: radau
  degree: 3
  intervals: 40
  mesh_refinement: {tolerance: 5.0e-7}
initial_guess:
  type: linear
verify:
  controllers: [nmpc]
  nmpc:
    horizon: 25
    dt: 0.02
    Q: [100, 100, 10, 10]
    R: 0.1
    codegen: true
  duration: 8.0
  cases: [nominal, params_10]
