# yaml-language-server: $schema=../ftceval.schema.json
# The double integrator with a one-step actuator delay: the force acts one sample after it
# is commanded, so the model carries the last command as a third state. That state is a pure
# delay (f_prev' = f: a zero row in A), so A is singular; constrained zonotopes step backward
# without A^-1 (design §6), zonotopes cannot.
name: delay
description: Double integrator (T = 1) whose force arrives one step late (singular A).
model:
  time: discrete
  states: [{name: p, unit: m}, {name: s, unit: m/s}, {name: f_prev, unit: N}]
  inputs: [{name: f, unit: N}]
  A: [[1, 1, 0.5], [0, 1, 1], [0, 0, 0]]
  B: [[0], [0], [1]]
constraints:
  states: {lower: [-10, -3, -1], upper: [10, 3, 1]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - name: weak-actuator
    strategy: accommodation
    inputs: {f: [-0.1, 0.1]}
    expect: not_tolerant
  - name: actuator-lost
    strategy: reconfiguration
    removed: [f]
    expect: not_tolerant
target: {center: [0, 0, 0], radius: [0.25, 0.25, 1]}
initial: {point: [4, 0, 0]}
specification: {max_steps: 8}
healthy: {expect: tolerant}
# Kernels (certified polytope stop test, design §6): the healthy one converges at iteration 5,
# the weak actuator's at 21; without the actuator the iterates approach the flat kernel
# (speed and delayed force 0) without reaching it and stop at the iteration cap, still an
# outer approximation of the kernel.
analysis: {sets: constrained}
mpc: {horizon: 10, Q: [1, 1, 0], R: [0.1], duration: 20}
