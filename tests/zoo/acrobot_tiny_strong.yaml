name: acrobot_tiny_strong
robot: {name: acrobot_tiny_strong.urdf, actuated: [joint2], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 0.1283}
horizon: {T: free}
