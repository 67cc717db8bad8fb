name: pendubot_tiny
robot: {name: pendubot_tiny.urdf, actuated: [joint1], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 0.2886}
horizon: {T: free}
