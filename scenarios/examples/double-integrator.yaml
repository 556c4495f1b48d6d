# yaml-language-server: $schema=../ftceval.schema.json
# A small linear example for the documentation: position and velocity, one force input.
name: double-integrator
description: Discrete double integrator (T = 1) with three kinds of actuator fault.
model:
  time: discrete
  states: [{name: p, unit: m}, {name: s, unit: m/s}]
  inputs: [{name: f, unit: N}]
  A: [[1, 1], [0, 1]]
  B: [[0.5], [1]]
constraints:
  states: {lower: [-10, -3], upper: [10, 3]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - name: weak-actuator
    strategy: accommodation
    inputs: {f: [-0.1, 0.1]}
    expect: not_tolerant
  - name: half-effective
    strategy: effectiveness
    effectiveness: {f: 0.5}
    expect: tolerant
  - name: actuator-lost
    strategy: reconfiguration
    removed: [f]
    expect: not_tolerant
target: {center: [0, 0], radius: 0.25}
initial: {point: [4, 0]}
specification: {max_steps: 8}
healthy: {expect: tolerant}
# Constrained zonotopes intersect exactly, so the kernel is the real one, strictly inside X
# (iterations 4, 21, 7; without the actuator the cap of 100): zonotopes cannot represent
# X ∩ Pre(X) and stop at X itself after one iteration. Same verdicts and brackets.
analysis: {sets: constrained}
mpc: {horizon: 10, Q: [1, 1], R: [0.1], duration: 20}
# `ftceval sweep scenarios/examples/double-integrator.yaml`: how little effectiveness is enough?
sweep: {fault: half-effective, input: f, kind: effectiveness, mildest: 1, harshest: 0, resolution: 0.02}
