name: paa_three_link
robot: {name: paa_three_link.urdf, actuated: [joint2, joint3], gravity: 9.81}
task: {kind: swing_up, initial: {q: [pi, 0, 0]}, final: {q: [0, 0, 0]}}
objective: {time: 1.0, effort: 0.001039}
horizon: {T: free}
