name: pendubot_unit_weak
robot: {name: pendubot_unit_weak.urdf, actuated: [joint1], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 0.002886}
horizon: {T: free}
