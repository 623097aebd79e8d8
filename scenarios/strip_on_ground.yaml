# Contact with an obstacle: a heavy steel strip lying on rigid ground is lifted at one end.
# The strip is a body of its thickness (it lies t/2 above the ground) and the ground a plane
# obstacle; contact is a barrier on the gap (physics.contact), so nothing ever sinks into it.
# Closed form (small deflection; the lifted part leaves the ground with zero curvature and zero
# slope): the strip leaves the ground over l = (24 E I h / q)^(1/4), the lift carries q l / 2, and
# the ground carries q l / 2 at the touchdown point beside the weight of the rest.
#   E I = 210e9 x 0.02 x 0.002^3 / 12 = 2.8 N m2, q = 7850 x 0.02 x 0.002 x 9.81 = 3.08034 N/m,
#   h = 0.01 m: l = 0.683428 m, lift q l / 2 = 1.05260 N.
# Measured at 100 segments: the lift 1.0522 N (l within 4e-4: the small-deflection theory's own
# error, (h / l)^2 ~ 2e-4, and the gap of the barrier, within 1 % of t).
name: strip_on_ground
description: A heavy strip on rigid ground lifted at one end by 10 mm (contact with an obstacle; closed-form checks).

materials:
  steel: {E: 210.0e9, density: 7850}
sections:
  strip: {type: rectangle, b: 0.02, t: 0.002}

geometry:
  rods:
    # laid t/2 + 20 micrometres (the barrier's reach, 1 % of t) above the ground: a contact scene starts apart
    - {name: strip, material: steel, section: strip, line: {start: [0, 0, 0.00102], end: [1.5, 0, 0.00102]},
       segments: 100, rest: straight}

contact:
  obstacles:
    - {name: ground, type: plane, point: [0, 0, 0], normal: [0, 0, 1]}

solver:
  method: newton
  tol: 1.0e-8   # the round-off floor of a 2 mm strip whose weight is 1e-8 of its axial stiffness per segment

recording:
  record_every: 1

stages:
  - name: lay-down
    description: Held at its start, self-weight on; the ground carries the strip.
    # the strip's own weight per node is about 1e-6 of the force its axial springs resolve in double
    # precision (E A / l x 1e-16 m), so this stage's residual floor is near 1e-6
    solver: {tol: 1.0e-5}
    actions:
      - {action: pin, nodes: all, axes: y}      # the scene is planar (xz)
      - {action: pin, nodes: strip.start}
      - {action: self_weight, g: [0, 0, -9.81]}
    expect:
      - {check: converged}
      - {check: no_clash}
      - {check: position, node: strip.end, axis: z, min: 0.001, max: 0.00102}   # t/2 + the barrier reach

  - name: lift
    description: The start lifted by h = 10 mm.
    actions:
      - {action: move, nodes: strip.start, by: [0, 0, 0.01]}
    expect:
      - {check: converged}
      - {check: no_clash}
      - {check: reaction_sum, nodes: strip.start, axis: z, value: 1.05260, tol: 0.0105}
