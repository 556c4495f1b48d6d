# yaml-language-server: $schema=../ftceval.schema.json
# Wheeled mobile robot, tracking-error model (paper, Section 5.2, Eqs. (23)-(24)).
name: robot-omega-faults
description: >
  Kinematic tracking-error model of a wheeled mobile robot in quasi-LPV form (B depends on
  e_x, e_y; Bd on e_theta). Two transient faults limit the angular speed omega; the capture
  basin is computed from where the robot is when each fault clears (the paper's E0), with a
  5-step specification.
model:
  time: discrete                 # Eq. (24): forward Euler already applied
  sample_time: 0.1               # T_s (the time axis of replays and fault windows)
  states:
    - {name: ex, unit: m}
    - {name: ey, unit: m}
    - {name: eth, unit: rad}
  inputs:
    - {name: v, unit: m/s}       # linear velocity v_l
    - {name: omega, unit: rad/s} # angular velocity
  disturbances:
    - {name: vr, unit: m/s}      # reference linear velocity v_lr
    - {name: omegar, unit: rad/s}
  constants: {Ts: 0.1}           # T_s = 0.1 s
  # Heading row: e_theta = theta_r - theta by Eq. (22), so d/dt e_theta = omega_r - omega. The
  # paper's Eqs. (23)-(24) print omega - omega_r, which contradicts Eq. (22) and the paper's
  # own "three sampling times" (with that sign the first E0 needs 5 steps); the rows for
  # e_x and e_y are the paper's (Kanayama's tracking-error model).
  A: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  B: [["-Ts", "Ts*ey"], [0, "-Ts*ex"], [0, "-Ts"]]
  Bd: [["Ts*cos(eth)", 0], ["Ts*sin(eth)", 0], [0, "Ts"]]
constraints:
  # The paper does not state error bounds; these contain both E0 and leave room to manoeuvre.
  states: {lower: [-5, -5, -3.1416], upper: [5, 5, 3.1416]}
  inputs: {lower: [0, -6.2832], upper: [3, 6.2832]}    # Eq. (26): 0 <= v <= 3, |omega| <= 2 pi
  # The paper leaves the reference speeds out; we choose a straight reference at 1 m/s.
  disturbances: {value: [1.0, 0.0]}
faults:
  - name: omega-0.2
    description: "-0.2 <= omega <= 0.2 for 2 < t < 4 s (fault scenario 1)"
    strategy: accommodation
    inputs: {omega: [-0.2, 0.2]}
    window: [2.0, 4.0]
    phase: after                 # capture basin from where the fault leaves the robot
    initial: {center: [0.52, -0.19, -0.59], radius: 0.01}
    expect: tolerant             # paper: at least 3 steps, within the 5-step specification
  - name: omega-0.01
    description: "-0.01 <= omega <= 0.01 for 8 < t < 12 s (fault scenario 2)"
    strategy: accommodation
    inputs: {omega: [-0.01, 0.01]}
    window: [8.0, 12.0]
    phase: after
    initial: {center: [3.45, 0.03, -1.86], radius: 0.01}
    expect: not_tolerant         # paper: at least 10 steps, beyond the 5-step specification
# "target the origin": a small box around zero error (the radius is ours: it must exceed
# E0's radius 0.01 for a whole box to fit into it).
target: {center: [0, 0, 0], radius: 0.05}
initial: {center: [0.52, -0.19, -0.59], radius: 0.01}
specification: {max_steps: 5, alpha: 0.2}
analysis:
  {semantics: varying, reduction: girard, order: 20, max_iterations: 50, max_capture_steps: 15,
   input_pieces: 64,
   # a box budget, not a clock, bounds the forward prover: the same bound on any machine
   # (its states confined to the backward basins C_0..C_6 and the norm of (ex, ey) bounded
   # along the trajectory, N = 6..9 of the second E0 are each excluded on the first box,
   # so one box per horizon gives the paper's bound 10: centre [10, 12], box [10, 13].
   # N = 10 needs 1,697 boxes (its heading domains split), about 1.8 CPU-s: max_boxes 2000
   # gives the lower bound 11, the centre alone [11, 12], the box [11, 13], and skips N = 11
   # by projection; N = 11, for the true 12, is not proven within 4,000,000 boxes (33 CPU-min))
   prover: {max_boxes: 1, max_seconds: 300}}
healthy: {expect: tolerant}
# Eq. (25). The full-timeline replay tracks a circle (v_r = 1 m/s, omega_r = -0.5 rad/s,
# radius 2 m), so that both faults strike while the robot turns (the assessment keeps the
# straight reference above); the heading error it builds, -0.6 and -1.96 rad when the
# windows end, is close to the paper's E0 (-0.59 and -1.86).
mpc:
  {horizon: 10, Q: [50, 50, 5], R: [0.1, 0.1], duration: 20.0,
   disturbance: [{at: 0, value: [1.0, -0.5]}]}
