name: flexible_joint_swing_up
description: >
  Time-optimal swing-up of a single link driven through a flexible joint (book (2.43), Fig. 2.14):
  a uniform 1 kg, 1 m rod, motor rotor 0.05 kg m^2, spring 20 N m/rad, |tau| <= 3 N m (0.6 of the
  4.905 N m holding torque), from hanging at rest to upright at rest. The state is the motor angle
  and the spring's deflection (the link's angle is their sum).
source: "book section 2.1.4, (2.43); the numbers are planner's choice (the book gives none)"
robot:
  name: single_link
  flexible:
    joint1: {rotor_inertia: 0.05, stiffness: 20.0}
  joints:
    joint1: {effort_limit: 3.0}
task:
  kind: swing_up
  initial: {q: [pi, 0]}
  final: {q: [0, 0]}
objective: {time: 1.0, effort: 0.0111}
horizon: {T: free}
verify:
  # the plan at 80 % of the torque bound, tracked by TVLQR (its default weights: 100 on every
  # position, 10 on every velocity), nominal and with every mass and inertia +-10 %
  controllers: [tvlqr]
  plan_torque_fraction: 0.8
  cases: [nominal, params_10]
