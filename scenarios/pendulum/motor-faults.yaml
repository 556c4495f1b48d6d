# yaml-language-server: $schema=../ftceval.schema.json
# Torque-driven pendulum balanced upright (theta = 0 up), a point mass at the tip:
#   theta' = omega,  omega' = (g/L) sin(theta) - b/(m L^2) omega + u/(m L^2).
# Mass and length of the pendulum link of the Quanser QUBE-Servo 2 (m_p = 0.024 kg,
# L_p = 0.129 m, Quanser QUBE-Servo 2 User Manual / Courseware); the viscous damping b and
# the torque bound are ours (the QUBE drives the pendulum through its rotary arm, here the
# torque acts on the pendulum directly).
name: pendulum-motor-faults
description: >
  Inverted pendulum written as continuous-time dynamics, forward Euler with T = 10 ms. Losing
  half of the motor torque is tolerable (holding it at 0.15 rad needs 4.5 mN m of the
  remaining 10 mN m); losing the motor is never capturable: the pendulum falls.
model:
  time: continuous
  discretization: euler
  sample_time: 0.01             # s
  states:
    - {name: theta, unit: rad}
    - {name: omega, unit: rad/s}
  inputs:
    - {name: u, unit: N m}
  constants: {g: 9.81, L: 0.129, m: 0.024, b: 5.0e-5}
  definitions:
    J: "m*L**2"                 # 4.0e-4 kg m^2
  dynamics:
    theta: "omega"
    omega: "g/L*sin(theta) - b/J*omega + u/J"
constraints:
  states: {lower: [-1.0, -10.0], upper: [1.0, 10.0]}
  inputs: {lower: [-0.02], upper: [0.02]}
faults:
  - name: half-torque
    description: "the motor delivers half of the commanded torque"
    strategy: effectiveness
    effectiveness: {u: 0.5}
    expect: tolerant            # a verified witness (tests/test_dynamics_scenarios.py)
  - name: motor-lost
    description: "the motor is lost: no torque at all"
    strategy: reconfiguration
    removed: [u]
    # the backward sets prove 36 steps, the forward prover every N up to 59 (no input
    # left: one enclosure of the unique trajectory decides every N);
    # the truth (the unique falling trajectory leaves X) is checked in arb arithmetic in
    # tests/test_dynamics_scenarios.py
    expect: not_tolerant
target: {center: [0, 0], radius: [0.02, 0.2]}
initial: {point: [0.15, 0.0]}
specification: {max_steps: 50}
analysis:
  {semantics: varying, max_capture_steps: 60,
   # boxes per horizon of the forward prover (its states confined to the backward basins):
   # every proof here takes one box; half-torque N = 16 stays open (not within 1,511
   # boxes), so a few boxes are all its attempt gets; a box budget and a generous clock
   # make the figures the same on any machine, however loaded
   prover: {max_boxes: 4, max_seconds: 300}}
healthy: {expect: tolerant}
mpc: {horizon: 20, Q: [100, 1], R: [1000], duration: 1.0}
