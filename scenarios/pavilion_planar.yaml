# ICD/ITKE Research Pavilion 2010 (Stuttgart): the planar stand-in.
#
# What it teaches: the cheapest model of the pavilion's strips (bending-vector
# strings held in their radial planes by guides), coupled only within each arch.
# The pavilion as built (pavilion.yaml) is one interlaced ring of framed strips;
# comparing the two shows what the coupling and the strips' twist add.
#
# Published figures: a ring of about 10 m outer diameter, 80 strips of 6.5 mm
# birch plywood forming 40 paired segmental arches (span about 3.5 m), about
# 400 kg in all. Each strip alternates bent and tensioned regions; neighbouring
# strips are coupled so that the tensioned region of one holds the bent region
# of the other. The engineers' simulation was staged: strips flat, elastic
# bending, coupling into one self-stabilising system, then loads.
#
# Here each arch is a pair of strips laid flat on one radial line and pinned
# at the inner foot (r = 1.5 m): `upper` (4.5 m) and the shorter `lower`
# (4.4 m). Their outer feet are pushed radially in to r = 5.0 m (span 3.5 m),
# so both buckle upwards into elastica arches, the upper one higher. The feet
# are clamped in their buckled direction, temporary steel ties pull the two
# strips together at every other interior node (2, 4, 6, 8 of 10), the strips
# are pinned together there and the ties removed: between the joints the
# longer strip bulges (bent region) and the shorter one is pulled straighter
# (tensioned region). Self-weight acts last. The pair is copied by a polar
# array of 40 (9 degrees apart), so the model is rotationally symmetric; each
# arch lies in its own radial plane and the solver keeps it there.
#
# SIMPLIFICATIONS (honest list):
# - Coupling is within each arch (upper_i with lower_i); neighbouring arches
#   are not joined, so the ring is 40 coupled arches side by side rather than
#   the single ring of the built pavilion.
# - Strips are particle-spring polylines with one (weak-axis, isotropic)
#   bending stiffness: no strip width geometry, no torsion, no plate action;
#   an arch pinned at both feet could swing about its chord, hence the clamps
#   after buckling (at zero end moment, so the shape does not change).
# - Straight, uniform strips of one width; the built pavilion had about 500
#   unique parts of varying width and length.
# - A lower strip of 4.3 m (a larger gap) did not converge in the pull-together
#   stage (the last tie increment fails even when cut back); 4.4 m does.
#
# Material: birch plywood, 6.5 mm (5 plies), bending parallel to the face grain.
# Source: "Handbook of Finnish Plywood", Finnish Forest Industries Federation
# (2002), characteristic values of birch plywood (EN 636 / EN 789 / EN 1072),
# as read for the 6.5 mm panel:
#   E (bending, parallel to face grain)   ~ 10.97 GPa  -> E = 10.97e9
#   bending strength f_m,k (parallel)     ~ 50.9 MPa   -> strength = 50.9e6
#   density (birch plywood)               ~ 680 kg/m3  -> density = 680
# The strength is the characteristic value (no k_mod / gamma_M), so the
# utilisation is stress / f_m,k. Check these against the edition in use.
# The temporary ties are steel (E = 200 GPa), massless here since they are
# removed before self-weight acts.
#
# Strip width 0.25 m: 40 x (4.5 + 4.4) m x 0.25 m x 0.0065 m x 680 kg/m3
#   = 393.38 kg (about 400 kg), weight x 9.81 m/s2 = 3859.0578 N
#   (the reaction_sum check in the last stage).
name: pavilion_planar
description: ICD/ITKE Research Pavilion 2010, the planar stand-in (40 paired bent birch plywood arches in a 10 m ring).

materials:
  birch_plywood: {E: 10.97e9, density: 680, strength: 50.9e6}
  steel: {E: 200.0e9, density: 0}
sections:
  strip: {type: rectangle, b: 0.25, t: 0.0065}
  rope: {type: area, A: 2.0e-5}

geometry:
  rods:
    - name: upper
      material: birch_plywood
      section: strip
      line: {start: [1.5, 0, 0], end: [6, 0, 0]}
      segments: 10
      rest: straight
      polar: {count: 40, axis: [0, 0, 1], centre: [0, 0, 0], angle: 360}
    - name: lower
      material: birch_plywood
      section: strip
      line: {start: [1.5, 0, 0], end: [5.9, 0, 0]}
      segments: 10
      rest: straight
      polar: {count: 40, axis: [0, 0, 1], centre: [0, 0, 0], angle: 360}

node_sets:
  inner_feet: upper_*.start
  inner_feet_lower: lower_*.start
  outer_feet: upper_*.end
  outer_feet_lower: lower_*.end
  feet: [inner_feet, inner_feet_lower, outer_feet, outer_feet_lower]
  couple_upper: {rods: "upper_*", nodes: "2:-2:2"}    # nodes 2, 4, 6, 8 of each strip
  couple_lower: {rods: "lower_*", nodes: "2:-2:2"}

# Contact is off: the stand-in lays each pair's two strips on one line (they are coupled along it), so
# their bodies coincide; every stage still reports its clearance.
contact: {enabled: false}

solver:
  method: newton
  tol: 1.0e-8
  max_iter: 200

recording:
  record_every: 0

stages:
  - name: pin-feet
    description: Strips laid flat (radial, polar array); every foot pinned where it lies.
    actions:
      - {action: pin, nodes: [inner_feet, inner_feet_lower], name: inner-pins}
      - {action: pin, nodes: [outer_feet, outer_feet_lower], name: outer-pins}
    expect:
      - {check: converged}
      - {check: max_displacement, max: 1.0e-9}

  - name: buckle
    description: Outer feet pushed radially in to r = 5.0 m (span 3.5 m); an upward sine hint on every strip picks the upward mode.
    actions:
      - {action: imperfection, nodes: all, each_rod: true, direction: [0, 0, 1], amplitude: 0.1}
      - {action: move, nodes: outer_feet, scale: {factor: 0.8333333333333334, centre: [0, 0, 0], axes: xy}, increments: 2}
      - {action: move, nodes: outer_feet_lower, scale: {factor: 0.847457627118644, centre: [0, 0, 0], axes: xy}, increments: 2}
    expect:
      - {check: converged}
      - {check: max_utilisation, max: 1.0}

  - name: pull-together
    description: Temporary cables pull the upper strip down onto the lower one at every other node.
    actions:
      - {action: clamp, nodes: feet, name: foot-clamps}
      - {action: cable, name: ties, a: couple_upper, b: couple_lower, material: steel, section: rope, length: 0.02, increments: 6}
    expect:
      - {check: converged}

  - name: couple
    description: Pin joints where the strips touch; the temporary cables are removed.
    actions:
      - {action: join, name: coupling, a: couple_upper, b: couple_lower, type: pinned}
      - {action: remove, name: ties}
    expect:
      - {check: converged}

  - name: self-weight
    description: Self-weight of the plywood, last.
    actions:
      - {action: self_weight, g: [0, 0, -9.81]}
    expect:
      - {check: converged}
      - {check: reaction_sum, axis: z, value: 3859.0578, tol: 1.0e-3}
      - {check: max_utilisation, max: 1.0}
