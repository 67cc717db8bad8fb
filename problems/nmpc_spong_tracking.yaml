name: nmpc_spong_tracking
description: >
  Issue 6 (a): NMPC tracking of the time-optimal swing-up of Spong's Acrobot (the plan of
  spong_acrobot_min_time.yaml, within 70 % of |tau2| <= 8 N m), side by side with TVLQR, nominally
  and in every +-10 % parameter case (each mass, each inertia, all together). NMPC: 25 steps of
  20 ms (0.5 s), RK4, terminal cost from the LQR Riccati solution at upright, code-generated
  sqpmethod real-time iteration (qrqp), re-solved every 20 ms on the 1 kHz plant.
source: issue 6; the swing-up of problems/spong_acrobot_min_time.yaml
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
  mesh_refinement: {tolerance: 5.0e-7}
verify:
  controllers: [nmpc, tvlqr]
  plan_torque_fraction: 0.7
  tvlqr: {Q: [1000, 100, 100, 10], R: 0.1}
  nmpc:
    horizon: 25
    dt: 0.02
    Q: [100, 100, 10, 10]
    R: 0.1
    solver: sqpmethod
    qpsol: qrqp
    rti: true
    codegen: true
  duration: 8.0
  cases: [nominal, params_10]
