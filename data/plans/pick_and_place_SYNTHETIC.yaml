# SYNTHETIC plan made by bench/bench_plan.py: a 6-joint pick-and-place of the IRB 140 in 0.9 s, rest to rest,
# central-difference velocities and accelerations at the via points (not a measurement)
header:
  stamp: {sec: 0, nanosec: 0}
  frame_id: ''
joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
points:
- positions: [-0.6, 0.3, 0.25, 0.0, -0.55, -0.4537856055185257]
  velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  effort: []
  time_from_start: {sec: 0, nanosec: 0}
- positions: [-0.55, 0.1, 0.2, 0.05, -0.3, -0.35378560551852567]
  velocities: [0.8850308641975304, -0.9776234567901234, -0.32253086419753085, 0.5100308641975309,
    1.3001543209876547, 1.020061728395062]
  accelerations: [3.557956104252401, 2.237118484224965, 0.3482938957475991, 0.15807184499314134,
    -2.585412379972565, 2.486282578875171]
  effort: []
  time_from_start: {sec: 0, nanosec: 162000000}
- positions: [0.0, -0.05, 0.1, 0.3, -0.05, 0.14621439448147427]
  velocities: [1.909722222222222, 8.326672684688674e-17, 5.551115123125783e-17, -1.6653345369377348e-16,
    -2.220446049250313e-16, 1.736111111111111]
  accelerations: [-6.661338147750939e-16, 3.394525891632372, 1.119898834019204, -1.770940500685871,
    -4.514424725651578, -2.220446049250313e-15]
  effort: []
  time_from_start: {sec: 0, nanosec: 450000000}
- positions: [0.55, 0.1, 0.2, 0.05, -0.3, 0.6462143944814744]
  velocities: [0.8850308641975306, 0.9776234567901231, 0.32253086419753074, -0.5100308641975309,
    -1.3001543209876543, 1.020061728395061]
  accelerations: [-3.5579561042524013, 2.237118484224965, 0.34829389574759917, 0.15807184499314153,
    -2.585412379972564, -2.4862825788751723]
  effort: []
  time_from_start: {sec: 0, nanosec: 738000000}
- positions: [0.6, 0.3, 0.25, 0.0, -0.55, 0.7462143944814743]
  velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  effort: []
  time_from_start: {sec: 0, nanosec: 900000000}
