name: realaigym_acrobot
robot: {name: realaigym_acrobot.urdf, actuated: [elbow], gravity: 9.81}
task: {kind: swing_up, initial: {q: [0, 0]}, final: {q: [pi, 0]}}
objective: {time: 1.0, effort: 0.04444}
horizon: {T: free}
