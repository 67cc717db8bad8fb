name: book_3_3_utgr_min_time
description: >
  Time-optimal swing-up of the book's section 3.3 gymnast robot (UTGR, Table 3.3: joint 1 passive,
  joints 2 and 3 actuated, g = 9.8) from the book's initial state [pi, 0, pi/6] at rest to upright
  at rest, under the largest torques the book's own partition control uses in our closed loop
  (x2, x3 wrapped, the reading that stretches the arm out: peaks 38.2 and 12.1 N m, inside the
  book's printed 45 / 15 N m). The book's law enters its attractive area at 6 s as printed; in our
  closed loop it never does (tests/test_book_controllers.py).
source: book section 3.3 (Table 3.3, x0); torque bounds measured from the book's controller
robot:
  name: book_utgr
  joints:
    joint2: {effort_limit: 38.2}
    joint3: {effort_limit: 12.1}
task:
  kind: swing_up
  initial: {q: [pi, 0, pi/6], v: 0}
  final: {q: [0, 0, 0], v: 0}
objective: {time: 1.0, effort: 1.0e-3}
horizon: {T: free}
# Not shipped (issue 14, item 4; issue 11): planned once on 2026-12-25 to T* = 1.03666 s (cost
# 1.18603, 156 intervals of degree 7, 65 s whole pipeline), verified and checked; the brute-force
# reference (benchmarks/zoo_reference.py --problem this file --starts 200 --out
# benchmarks/book_reference.json) ends at T = 0.95929 s with the higher cost 1.23312. But the same
# file with its guesses perturbed at 1e-10 (the fragility test of shipped problems) planned
# 1.02709 s and 1.02736 s (seeds 1 and 3): the search does not reach one basin on every rounding
# path; and the plan's passive residual, 3.7e-6 N m, is the robot-scaled refinement tolerance
# (3.82e-6), above the 1e-6 of the shipped problems. TVLQR at the full limits tracked 11 of 15
# nominal and +-10 % cases; a reference planned at 85 % of the limits ran over 10 minutes.
