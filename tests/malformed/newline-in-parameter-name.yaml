# expect: 11:14: parameters.p\nfake.yaml:1:1: injected: must be a name: letters, digits and _, not starting with a digit
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 'p'], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
parameters: {"p\nfake.yaml:1:1: injected": {range: [0, 1]}}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
