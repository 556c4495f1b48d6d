# expect: 14:5: parameters.str.list[float]: unknown key 'list[float]'
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 0.1], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
parameters:
  str:
    range: [0, 1]
    list[float]: 2
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
