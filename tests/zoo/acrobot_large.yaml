name: acrobot_large
robot: {name: acrobot_large.urdf, actuated: [joint2], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 2.598e-06}
horizon: {T: free}
