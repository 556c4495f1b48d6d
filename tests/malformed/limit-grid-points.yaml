# expect: 11:13: parameters: the parameter grid has 104060401 points (101 x 101 x 101 x 101), beyond the limit of 10000 (raise it with analysis.limits.grid_points, up to 1000000; see Limits in scenarios/README.md)
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, '0.1+a+b+c+d'], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
parameters: {a: {range: [0, 0.01], points: 101}, b: {range: [0, 0.01], points: 101}, c: {range: [0, 0.01], points: 101}, d: {range: [0, 0.01], points: 101}}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
