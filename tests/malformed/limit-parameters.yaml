# expect: 11:13: parameters: 6 entries, beyond the limit of 4 (raise it with analysis.limits.parameters, up to 8; see Limits in scenarios/README.md)
name: base
model:
  states: [x, y]
  inputs: [u]
  A: [[1, 'a+b+c+d+e+f'], [0, 1]]
  B: [[0], [0.1]]
constraints:
  states: {lower: [-1, -1], upper: [1, 1]}
  inputs: {lower: [-1], upper: [1]}
parameters: {a: {range: [0, 1]}, b: {range: [0, 1]}, c: {range: [0, 1]}, d: {range: [0, 1]}, e: {range: [0, 1]}, f: {range: [0, 1]}}
target: {center: [0, 0], radius: 0.1}
initial: {point: [0.5, 0]}
specification: {max_steps: 5}
