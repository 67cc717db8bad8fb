name: acrobot_spong_weak
robot: {name: acrobot_spong_weak.urdf, actuated: [joint2], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 0.01155}
horizon: {T: free}
