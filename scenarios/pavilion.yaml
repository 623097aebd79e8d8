# ICD/ITKE Research Pavilion 2010 (Stuttgart), assembly at built scale.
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
name: pavilion
description: ICD/ITKE Research Pavilion 2010 assembly at built scale (40 paired bent birch plywood arches in a 10 m ring).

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
  inner_feet: [upper_0.start, upper_1.start, upper_2.start, upper_3.start, upper_4.start, upper_5.start, upper_6.start, upper_7.start, upper_8.start, upper_9.start, upper_10.start, upper_11.start, upper_12.start, upper_13.start, upper_14.start, upper_15.start, upper_16.start, upper_17.start, upper_18.start, upper_19.start, upper_20.start, upper_21.start, upper_22.start, upper_23.start, upper_24.start, upper_25.start, upper_26.start, upper_27.start, upper_28.start, upper_29.start, upper_30.start, upper_31.start, upper_32.start, upper_33.start, upper_34.start, upper_35.start, upper_36.start, upper_37.start, upper_38.start, upper_39.start]
  inner_feet_lower: [lower_0.start, lower_1.start, lower_2.start, lower_3.start, lower_4.start, lower_5.start, lower_6.start, lower_7.start, lower_8.start, lower_9.start, lower_10.start, lower_11.start, lower_12.start, lower_13.start, lower_14.start, lower_15.start, lower_16.start, lower_17.start, lower_18.start, lower_19.start, lower_20.start, lower_21.start, lower_22.start, lower_23.start, lower_24.start, lower_25.start, lower_26.start, lower_27.start, lower_28.start, lower_29.start, lower_30.start, lower_31.start, lower_32.start, lower_33.start, lower_34.start, lower_35.start, lower_36.start, lower_37.start, lower_38.start, lower_39.start]
  outer_feet: [upper_0.end, upper_1.end, upper_2.end, upper_3.end, upper_4.end, upper_5.end, upper_6.end, upper_7.end, upper_8.end, upper_9.end, upper_10.end, upper_11.end, upper_12.end, upper_13.end, upper_14.end, upper_15.end, upper_16.end, upper_17.end, upper_18.end, upper_19.end, upper_20.end, upper_21.end, upper_22.end, upper_23.end, upper_24.end, upper_25.end, upper_26.end, upper_27.end, upper_28.end, upper_29.end, upper_30.end, upper_31.end, upper_32.end, upper_33.end, upper_34.end, upper_35.end, upper_36.end, upper_37.end, upper_38.end, upper_39.end]
  outer_feet_lower: [lower_0.end, lower_1.end, lower_2.end, lower_3.end, lower_4.end, lower_5.end, lower_6.end, lower_7.end, lower_8.end, lower_9.end, lower_10.end, lower_11.end, lower_12.end, lower_13.end, lower_14.end, lower_15.end, lower_16.end, lower_17.end, lower_18.end, lower_19.end, lower_20.end, lower_21.end, lower_22.end, lower_23.end, lower_24.end, lower_25.end, lower_26.end, lower_27.end, lower_28.end, lower_29.end, lower_30.end, lower_31.end, lower_32.end, lower_33.end, lower_34.end, lower_35.end, lower_36.end, lower_37.end, lower_38.end, lower_39.end]
  feet: [inner_feet, inner_feet_lower, outer_feet, outer_feet_lower]
  couple_upper: [upper_0.2, upper_0.4, upper_0.6, upper_0.8, upper_1.2, upper_1.4, upper_1.6, upper_1.8, upper_2.2, upper_2.4, upper_2.6, upper_2.8, upper_3.2, upper_3.4, upper_3.6, upper_3.8, upper_4.2, upper_4.4, upper_4.6, upper_4.8, upper_5.2, upper_5.4, upper_5.6, upper_5.8, upper_6.2, upper_6.4, upper_6.6, upper_6.8, upper_7.2, upper_7.4, upper_7.6, upper_7.8, upper_8.2, upper_8.4, upper_8.6, upper_8.8, upper_9.2, upper_9.4, upper_9.6, upper_9.8, upper_10.2, upper_10.4, upper_10.6, upper_10.8, upper_11.2, upper_11.4, upper_11.6, upper_11.8, upper_12.2, upper_12.4, upper_12.6, upper_12.8, upper_13.2, upper_13.4, upper_13.6, upper_13.8, upper_14.2, upper_14.4, upper_14.6, upper_14.8, upper_15.2, upper_15.4, upper_15.6, upper_15.8, upper_16.2, upper_16.4, upper_16.6, upper_16.8, upper_17.2, upper_17.4, upper_17.6, upper_17.8, upper_18.2, upper_18.4, upper_18.6, upper_18.8, upper_19.2, upper_19.4, upper_19.6, upper_19.8, upper_20.2, upper_20.4, upper_20.6, upper_20.8, upper_21.2, upper_21.4, upper_21.6, upper_21.8, upper_22.2, upper_22.4, upper_22.6, upper_22.8, upper_23.2, upper_23.4, upper_23.6, upper_23.8, upper_24.2, upper_24.4, upper_24.6, upper_24.8, upper_25.2, upper_25.4, upper_25.6, upper_25.8, upper_26.2, upper_26.4, upper_26.6, upper_26.8, upper_27.2, upper_27.4, upper_27.6, upper_27.8, upper_28.2, upper_28.4, upper_28.6, upper_28.8, upper_29.2, upper_29.4, upper_29.6, upper_29.8, upper_30.2, upper_30.4, upper_30.6, upper_30.8, upper_31.2, upper_31.4, upper_31.6, upper_31.8, upper_32.2, upper_32.4, upper_32.6, upper_32.8, upper_33.2, upper_33.4, upper_33.6, upper_33.8, upper_34.2, upper_34.4, upper_34.6, upper_34.8, upper_35.2, upper_35.4, upper_35.6, upper_35.8, upper_36.2, upper_36.4, upper_36.6, upper_36.8, upper_37.2, upper_37.4, upper_37.6, upper_37.8, upper_38.2, upper_38.4, upper_38.6, upper_38.8, upper_39.2, upper_39.4, upper_39.6, upper_39.8]
  couple_lower: [lower_0.2, lower_0.4, lower_0.6, lower_0.8, lower_1.2, lower_1.4, lower_1.6, lower_1.8, lower_2.2, lower_2.4, lower_2.6, lower_2.8, lower_3.2, lower_3.4, lower_3.6, lower_3.8, lower_4.2, lower_4.4, lower_4.6, lower_4.8, lower_5.2, lower_5.4, lower_5.6, lower_5.8, lower_6.2, lower_6.4, lower_6.6, lower_6.8, lower_7.2, lower_7.4, lower_7.6, lower_7.8, lower_8.2, lower_8.4, lower_8.6, lower_8.8, lower_9.2, lower_9.4, lower_9.6, lower_9.8, lower_10.2, lower_10.4, lower_10.6, lower_10.8, lower_11.2, lower_11.4, lower_11.6, lower_11.8, lower_12.2, lower_12.4, lower_12.6, lower_12.8, lower_13.2, lower_13.4, lower_13.6, lower_13.8, lower_14.2, lower_14.4, lower_14.6, lower_14.8, lower_15.2, lower_15.4, lower_15.6, lower_15.8, lower_16.2, lower_16.4, lower_16.6, lower_16.8, lower_17.2, lower_17.4, lower_17.6, lower_17.8, lower_18.2, lower_18.4, lower_18.6, lower_18.8, lower_19.2, lower_19.4, lower_19.6, lower_19.8, lower_20.2, lower_20.4, lower_20.6, lower_20.8, lower_21.2, lower_21.4, lower_21.6, lower_21.8, lower_22.2, lower_22.4, lower_22.6, lower_22.8, lower_23.2, lower_23.4, lower_23.6, lower_23.8, lower_24.2, lower_24.4, lower_24.6, lower_24.8, lower_25.2, lower_25.4, lower_25.6, lower_25.8, lower_26.2, lower_26.4, lower_26.6, lower_26.8, lower_27.2, lower_27.4, lower_27.6, lower_27.8, lower_28.2, lower_28.4, lower_28.6, lower_28.8, lower_29.2, lower_29.4, lower_29.6, lower_29.8, lower_30.2, lower_30.4, lower_30.6, lower_30.8, lower_31.2, lower_31.4, lower_31.6, lower_31.8, lower_32.2, lower_32.4, lower_32.6, lower_32.8, lower_33.2, lower_33.4, lower_33.6, lower_33.8, lower_34.2, lower_34.4, lower_34.6, lower_34.8, lower_35.2, lower_35.4, lower_35.6, lower_35.8, lower_36.2, lower_36.4, lower_36.6, lower_36.8, lower_37.2, lower_37.4, lower_37.6, lower_37.8, lower_38.2, lower_38.4, lower_38.6, lower_38.8, lower_39.2, lower_39.4, lower_39.6, lower_39.8]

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
