name: bilinear
model:
  states: [x, y]
  inputs: [u]
  constants: {h: 0.1}
  A: [[1, 0], ["-0.5*h", 1]]
  B: [["h*p*y"], ["h"]]
parameters:
  p: {range: [0.5, 1.5], points: 3}
constraints:
  states: {lower: [-3, -3], upper: [3, 3]}
  inputs: {lower: [-2], upper: [2]}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0, 0]}
specification: {max_steps: 2}
