name: spong_acrobot_min_time
description: >
  Time-optimal swing-up of Spong's Acrobot (book Table 3.1) from hanging down at rest to upright
  at rest, |tau2| <= 8 N m, viscous damping 0.1 N m s/rad on both joints (the torque limit and
  damping of Drake's Acrobot example), g = 9.8.
source: book Table 3.1 (Acrobot); torque limit and damping as Drake's acrobot example
robot:
  name: spong_acrobot
  all_joints: {damping: 0.1}
  joints:
    joint2: {effort_limit: 8.0}
task:
  kind: swing_up
  initial: {q: [pi, 0], v: 0}
  final: {q: [0, 0], v: 0}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free, min: 1.0, max: 8.0, guess: 3.0}
transcription:
  method: radau
  degree: 3
  intervals: 100
  mesh_refinement: {tolerance: 1.0e-7}
verify:
  controllers: [tvlqr, pd, feedforward]
  plan_torque_fraction: 0.7
  tvlqr: {Q: [1000, 100, 100, 10], R: 0.1}
  duration: 8.0
  cases: [nominal, params_10, params_20, delays, impulse]
  impulse: {torque: 2.0, duration: 0.02, at: 0.5}
