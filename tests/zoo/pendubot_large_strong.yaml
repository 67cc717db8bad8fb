name: pendubot_large_strong
robot: {name: pendubot_large_strong.urdf, actuated: [joint1], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 1.804e-08}
horizon: {T: free}
