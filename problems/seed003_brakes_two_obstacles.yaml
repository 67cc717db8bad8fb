name: seed003_brakes_two_obstacles
description: >
  Minimum-time rest-to-rest manoeuvre of the seed-003 arm (horizontal plane, joint 1 active with
  |tau1| <= 2 N m, joint 2 passive with a brake that holds or dissipates up to 2 N m) from
  q = [0, 0] to q = [pi/2, 0] between two discs. 'sweep' blocks the straight joint-space path
  (the stretched arm turning through 45 deg); 'behind' blocks both mirror-image brake-free optima
  (each swings the elbow about 98 deg past the base). The planner chooses the brake torque:
  |tau_b| <= 2 N m and tau_b v2 <= 0 (it only resists motion).
source: seed 003, Table 1 (arm and task q0 = [0, 0] to qd = [90 deg, 0]); obstacles, torque and brake limits chosen by planner (the seed gives none)
robot:
  name: seed003_arm
  joints:
    joint1: {effort_limit: 2.0}
    joint2: {brake_torque: 2.0}
task:
  kind: rest_to_rest
  initial: {q: [0, 0]}
  final: {q: [pi/2, 0]}
objective: {time: 1, effort: 1.0e-3}
horizon: {T: free}
scene:
  margin: 0.01
  link_radius: 0.02
  obstacles:
    - {type: circle, name: sweep, center: [-0.44, 0.44], radius: 0.09}
    - {type: circle, name: behind, center: [0.2, -0.2], radius: 0.18}
verify:
  plan_torque_fraction: 0.8     # 20 % of the motor and the brake kept for feedback
  cases: [nominal, params_10, impulse]
  duration: 3.0
