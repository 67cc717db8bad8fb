name: acrobot_damped
robot: {name: acrobot_damped.urdf, actuated: [joint2], gravity: 9.81, joints: {joint1: {damping: 0.05}, joint2: {damping: 0.1, armature: 0.05}}}
task: {kind: swing_up, initial: {q: [pi, 0]}, final: {q: [0, 0]}}
objective: {time: 1.0, effort: 0.004156}
horizon: {T: free}
