name: two-parameters
model:
  states: [p, s]
  inputs: [f]
  A: [[1, 1], [0, 1]]
  B: [["0.5*g"], ["g*k"]]
parameters:
  g: {range: [0.9, 1.1], points: 3}
  k: {range: [0.95, 1.05], points: 3}
constraints:
  states: {lower: [-10, -3], upper: [10, 3]}
  inputs: {lower: [-1], upper: [1]}
target: {center: [0, 0], radius: 0.25}
initial: {point: [4, 0]}
specification: {max_steps: 8}
mpc: {horizon: 10, Q: [1, 1], R: [0.1], duration: 20}
