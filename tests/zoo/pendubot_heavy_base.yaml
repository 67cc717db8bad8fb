name: pendubot_heavy_base
robot: {name: pendubot_heavy_base.urdf, actuated: [joint1], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 1.663e-06}
horizon: {T: free}
