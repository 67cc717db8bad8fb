# Spong's Acrobot on 30 Radau intervals from the straight line, refined by the default: 1-4 s a plan.
# The base problem of benchmarks/sweep.py and of tests/test_sweep.py's sweeps.
name: cheap_acrobot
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
transcription: {method: radau, degree: 3, intervals: 30}
initial_guess: {type: linear}
