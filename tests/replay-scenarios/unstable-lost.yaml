# An unstable plant that loses its only actuator: the closed-loop replay must diverge.
name: unstable-lost
model:
  time: discrete
  states: [{name: x, unit: m}, {name: y}]
  inputs: [u]
  A: [[1.5, 0], [0, 0.5]]
  B: [[1], [0]]
constraints:
  states: {lower: [-10, -10], upper: [10, 10]}
  inputs: {lower: [-1], upper: [1]}
faults:
  - {name: lost, strategy: reconfiguration, removed: [u]}
target: {center: [0, 0], radius: 0.25}
initial: {point: [1, 1]}
specification: {max_steps: 8}
mpc: {horizon: 10, Q: [1, 1], R: [0.1], duration: 30}
