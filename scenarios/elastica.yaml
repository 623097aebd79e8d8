# A plywood strip laid flat, pinned at both ends, pushed together until it
# buckles into an elastica arch, then loaded by its own weight.
# Closed form (pinned-pinned elastica, end shortening 25 %): rise = k L / K(k) = 0.5848 m
# for L = 2 m; 16 segments reach it within 0.3 %.
name: elastica
description: Pinned-pinned elastica arch from a flat strip (closed-form check).

materials:
  plywood: {E: 5.0e9, density: 600, strength: 40.0e6}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}

geometry:
  rods:
    - name: strip
      material: plywood
      section: strip
      line: {start: [0, 0, 0], end: [2, 0, 0]}
      segments: 16
      rest: straight

node_sets:
  ends: [strip.start, strip.end]

solver:
  method: newton
  tol: 1.0e-9

recording:
  record_every: 2

stages:
  - name: pin-ends
    actions:
      - action: pin
        nodes: strip.start
      - action: pin
        nodes: strip.end
        name: right-foot
    expect:
      - {check: max_displacement, max: 1.0e-12}

  - name: buckle
    description: Push the right foot 0.5 m inwards; a small sine hint picks the upward mode.
    actions:
      - action: imperfection
        nodes: strip
        direction: [0, 0, 1]
        amplitude: 0.01
      - action: move
        nodes: strip.end
        by: [-0.5, 0, 0]
        increments: 4
    expect:
      - {check: converged}
      - {check: position, node: strip@0.5, axis: z, value: 0.5848, tol: 0.003}
      - {check: reaction_sum, nodes: ends, axis: x, value: 0.0, tol: 1.0e-6}

  - name: self-weight
    actions:
      - action: self_weight
        g: [0, 0, -9.81]
    expect:
      - {check: reaction_sum, axis: z, value: 2.3544, tol: 1.0e-6}
      - {check: max_utilisation, max: 1.0}
