# ICD/ITKE Research Pavilion 2010 (Stuttgart), assembly at built scale.
#
# Published figures: a ring of about 10 m outer diameter, 80 strips of 6.5 mm
# birch plywood forming 40 paired segmental arches (span about 3.5 m), about
# 400 kg in all. Each arch here is a pair of strips, `upper` and `lower`, both
# of flat length 4.5 m, laid flat on one radial line, both pinned at the inner
# foot (r = 1.5 m); their outer feet are pushed in to r = 5.0 m (span 3.5 m) and
# both buckle upward into an elastica arch. The feet are then clamped in their
# buckled direction and the two strips are joined with pin joints at every
# other interior node (nodes 2, 4, 6, 8 of 10; nodes 1, 3, 5, 7, 9 stay free,
# so coupled and free regions alternate); self-weight acts last.
# The rod pair is copied by a polar array of 40 (9 degrees apart), so the model
# is rotationally symmetric.
#
# SIMPLIFICATIONS (honest list):
# - The two strips of a pair have the SAME length, so they buckle into the same
#   arch and the joins close no gap (the pair acts as a doubled strip). A version
#   with a shorter lower strip (4.1-4.4 m), pulled onto the upper one by
#   temporary cables before joining, did not converge (Newton cut back 12 times
#   in the pull-together stage), so there is no temporary cable/support stage.
# - The feet are clamped after buckling (at zero end moment, so the shape does
#   not change): a pinned-pinned arch in 3D can swing about its chord.
# - Coupling is within each arch (upper_i with lower_i) only; neighbouring
#   arches are NOT coupled to each other, so the ring is 40 independent paired
#   arches standing side by side, not the single self-stabilising ring of the
#   built pavilion (whose strips were joined across neighbours).
# - The rods are particle-spring polylines with one (weak-axis, isotropic)
#   bending stiffness: no strip width geometry, no torsion, no plate action.
# - The strips are straight, uniform and of one width; the built pavilion had
#   about 500 unique parts of varying width and length.
# - `move` translates all of its nodes by one vector, so the radial foot moves
#   are listed once per arch and strip (80 move actions, generated).
#
# Material: birch plywood, 6.5 mm (5 plies), bending parallel to the face grain.
# Source: "Handbook of Finnish Plywood", Finnish Forest Industries Federation /
# Metsä Wood (2002), section on birch plywood characteristic values (to EN 636 /
# EN 789 / EN 1072); values as we read them for the 6.5 mm panel:
#   E (bending, parallel to face grain)   ~ 10.97 GPa  -> E = 10.97e9
#   bending strength f_m,k (parallel)     ~ 50.9 MPa   -> strength = 50.9e6
#   density (birch plywood)               ~ 680 kg/m3  -> density = 680
# The strength is the characteristic value (no partial factor k_mod / gamma_M),
# so the utilisation is stress / f_m,k. Check these against the edition in use.
#
# Strip width 0.25 m: 40 x (4.5 + 4.5) m x 0.25 m x 0.0065 m x 680 kg/m3
#   = 397.8 kg (about 400 kg), weight 40 x 9.0 x 0.25 x 0.0065 x 680 x 9.81 N
#   = 3902.4180 N (see the reaction_sum check in the last stage).
name: pavilion
description: ICD/ITKE Research Pavilion 2010 assembly at built scale (40 paired bent birch plywood arches in a 10 m ring).

materials:
  birch_plywood: {E: 10.97e9, density: 680, strength: 50.9e6}
sections:
  strip: {type: rectangle, b: 0.25, t: 0.0065}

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
      line: {start: [1.5, 0, 0], end: [6, 0, 0]}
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
    description: Outer feet pushed radially in to r = 5.0 m (span 3.5 m); an upward sine hint picks the upward mode.
    actions:
      - {action: imperfection, nodes: upper_0, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_0, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_1, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_1, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_2, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_2, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_3, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_3, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_4, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_4, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_5, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_5, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_6, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_6, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_7, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_7, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_8, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_8, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_9, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_9, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_10, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_10, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_11, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_11, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_12, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_12, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_13, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_13, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_14, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_14, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_15, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_15, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_16, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_16, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_17, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_17, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_18, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_18, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_19, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_19, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_20, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_20, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_21, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_21, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_22, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_22, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_23, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_23, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_24, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_24, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_25, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_25, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_26, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_26, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_27, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_27, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_28, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_28, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_29, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_29, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_30, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_30, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_31, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_31, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_32, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_32, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_33, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_33, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_34, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_34, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_35, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_35, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_36, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_36, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_37, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_37, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_38, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_38, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: upper_39, direction: [0, 0, 1], amplitude: 0.1}
      - {action: imperfection, nodes: lower_39, direction: [0, 0, 1], amplitude: 0.1}
      - {action: move, nodes: upper_0.end, by: [-1, -0, 0], increments: 2}
      - {action: move, nodes: lower_0.end, by: [-1, -0, 0], increments: 2}
      - {action: move, nodes: upper_1.end, by: [-0.987688340595, -0.15643446504, 0], increments: 2}
      - {action: move, nodes: lower_1.end, by: [-0.987688340595, -0.15643446504, 0], increments: 2}
      - {action: move, nodes: upper_2.end, by: [-0.951056516295, -0.309016994375, 0], increments: 2}
      - {action: move, nodes: lower_2.end, by: [-0.951056516295, -0.309016994375, 0], increments: 2}
      - {action: move, nodes: upper_3.end, by: [-0.891006524188, -0.45399049974, 0], increments: 2}
      - {action: move, nodes: lower_3.end, by: [-0.891006524188, -0.45399049974, 0], increments: 2}
      - {action: move, nodes: upper_4.end, by: [-0.809016994375, -0.587785252292, 0], increments: 2}
      - {action: move, nodes: lower_4.end, by: [-0.809016994375, -0.587785252292, 0], increments: 2}
      - {action: move, nodes: upper_5.end, by: [-0.707106781187, -0.707106781187, 0], increments: 2}
      - {action: move, nodes: lower_5.end, by: [-0.707106781187, -0.707106781187, 0], increments: 2}
      - {action: move, nodes: upper_6.end, by: [-0.587785252292, -0.809016994375, 0], increments: 2}
      - {action: move, nodes: lower_6.end, by: [-0.587785252292, -0.809016994375, 0], increments: 2}
      - {action: move, nodes: upper_7.end, by: [-0.45399049974, -0.891006524188, 0], increments: 2}
      - {action: move, nodes: lower_7.end, by: [-0.45399049974, -0.891006524188, 0], increments: 2}
      - {action: move, nodes: upper_8.end, by: [-0.309016994375, -0.951056516295, 0], increments: 2}
      - {action: move, nodes: lower_8.end, by: [-0.309016994375, -0.951056516295, 0], increments: 2}
      - {action: move, nodes: upper_9.end, by: [-0.15643446504, -0.987688340595, 0], increments: 2}
      - {action: move, nodes: lower_9.end, by: [-0.15643446504, -0.987688340595, 0], increments: 2}
      - {action: move, nodes: upper_10.end, by: [-6.12323399574e-17, -1, 0], increments: 2}
      - {action: move, nodes: lower_10.end, by: [-6.12323399574e-17, -1, 0], increments: 2}
      - {action: move, nodes: upper_11.end, by: [0.15643446504, -0.987688340595, 0], increments: 2}
      - {action: move, nodes: lower_11.end, by: [0.15643446504, -0.987688340595, 0], increments: 2}
      - {action: move, nodes: upper_12.end, by: [0.309016994375, -0.951056516295, 0], increments: 2}
      - {action: move, nodes: lower_12.end, by: [0.309016994375, -0.951056516295, 0], increments: 2}
      - {action: move, nodes: upper_13.end, by: [0.45399049974, -0.891006524188, 0], increments: 2}
      - {action: move, nodes: lower_13.end, by: [0.45399049974, -0.891006524188, 0], increments: 2}
      - {action: move, nodes: upper_14.end, by: [0.587785252292, -0.809016994375, 0], increments: 2}
      - {action: move, nodes: lower_14.end, by: [0.587785252292, -0.809016994375, 0], increments: 2}
      - {action: move, nodes: upper_15.end, by: [0.707106781187, -0.707106781187, 0], increments: 2}
      - {action: move, nodes: lower_15.end, by: [0.707106781187, -0.707106781187, 0], increments: 2}
      - {action: move, nodes: upper_16.end, by: [0.809016994375, -0.587785252292, 0], increments: 2}
      - {action: move, nodes: lower_16.end, by: [0.809016994375, -0.587785252292, 0], increments: 2}
      - {action: move, nodes: upper_17.end, by: [0.891006524188, -0.45399049974, 0], increments: 2}
      - {action: move, nodes: lower_17.end, by: [0.891006524188, -0.45399049974, 0], increments: 2}
      - {action: move, nodes: upper_18.end, by: [0.951056516295, -0.309016994375, 0], increments: 2}
      - {action: move, nodes: lower_18.end, by: [0.951056516295, -0.309016994375, 0], increments: 2}
      - {action: move, nodes: upper_19.end, by: [0.987688340595, -0.15643446504, 0], increments: 2}
      - {action: move, nodes: lower_19.end, by: [0.987688340595, -0.15643446504, 0], increments: 2}
      - {action: move, nodes: upper_20.end, by: [1, -1.22464679915e-16, 0], increments: 2}
      - {action: move, nodes: lower_20.end, by: [1, -1.22464679915e-16, 0], increments: 2}
      - {action: move, nodes: upper_21.end, by: [0.987688340595, 0.15643446504, 0], increments: 2}
      - {action: move, nodes: lower_21.end, by: [0.987688340595, 0.15643446504, 0], increments: 2}
      - {action: move, nodes: upper_22.end, by: [0.951056516295, 0.309016994375, 0], increments: 2}
      - {action: move, nodes: lower_22.end, by: [0.951056516295, 0.309016994375, 0], increments: 2}
      - {action: move, nodes: upper_23.end, by: [0.891006524188, 0.45399049974, 0], increments: 2}
      - {action: move, nodes: lower_23.end, by: [0.891006524188, 0.45399049974, 0], increments: 2}
      - {action: move, nodes: upper_24.end, by: [0.809016994375, 0.587785252292, 0], increments: 2}
      - {action: move, nodes: lower_24.end, by: [0.809016994375, 0.587785252292, 0], increments: 2}
      - {action: move, nodes: upper_25.end, by: [0.707106781187, 0.707106781187, 0], increments: 2}
      - {action: move, nodes: lower_25.end, by: [0.707106781187, 0.707106781187, 0], increments: 2}
      - {action: move, nodes: upper_26.end, by: [0.587785252292, 0.809016994375, 0], increments: 2}
      - {action: move, nodes: lower_26.end, by: [0.587785252292, 0.809016994375, 0], increments: 2}
      - {action: move, nodes: upper_27.end, by: [0.45399049974, 0.891006524188, 0], increments: 2}
      - {action: move, nodes: lower_27.end, by: [0.45399049974, 0.891006524188, 0], increments: 2}
      - {action: move, nodes: upper_28.end, by: [0.309016994375, 0.951056516295, 0], increments: 2}
      - {action: move, nodes: lower_28.end, by: [0.309016994375, 0.951056516295, 0], increments: 2}
      - {action: move, nodes: upper_29.end, by: [0.15643446504, 0.987688340595, 0], increments: 2}
      - {action: move, nodes: lower_29.end, by: [0.15643446504, 0.987688340595, 0], increments: 2}
      - {action: move, nodes: upper_30.end, by: [1.83697019872e-16, 1, 0], increments: 2}
      - {action: move, nodes: lower_30.end, by: [1.83697019872e-16, 1, 0], increments: 2}
      - {action: move, nodes: upper_31.end, by: [-0.15643446504, 0.987688340595, 0], increments: 2}
      - {action: move, nodes: lower_31.end, by: [-0.15643446504, 0.987688340595, 0], increments: 2}
      - {action: move, nodes: upper_32.end, by: [-0.309016994375, 0.951056516295, 0], increments: 2}
      - {action: move, nodes: lower_32.end, by: [-0.309016994375, 0.951056516295, 0], increments: 2}
      - {action: move, nodes: upper_33.end, by: [-0.45399049974, 0.891006524188, 0], increments: 2}
      - {action: move, nodes: lower_33.end, by: [-0.45399049974, 0.891006524188, 0], increments: 2}
      - {action: move, nodes: upper_34.end, by: [-0.587785252292, 0.809016994375, 0], increments: 2}
      - {action: move, nodes: lower_34.end, by: [-0.587785252292, 0.809016994375, 0], increments: 2}
      - {action: move, nodes: upper_35.end, by: [-0.707106781187, 0.707106781187, 0], increments: 2}
      - {action: move, nodes: lower_35.end, by: [-0.707106781187, 0.707106781187, 0], increments: 2}
      - {action: move, nodes: upper_36.end, by: [-0.809016994375, 0.587785252292, 0], increments: 2}
      - {action: move, nodes: lower_36.end, by: [-0.809016994375, 0.587785252292, 0], increments: 2}
      - {action: move, nodes: upper_37.end, by: [-0.891006524188, 0.45399049974, 0], increments: 2}
      - {action: move, nodes: lower_37.end, by: [-0.891006524188, 0.45399049974, 0], increments: 2}
      - {action: move, nodes: upper_38.end, by: [-0.951056516295, 0.309016994375, 0], increments: 2}
      - {action: move, nodes: lower_38.end, by: [-0.951056516295, 0.309016994375, 0], increments: 2}
      - {action: move, nodes: upper_39.end, by: [-0.987688340595, 0.15643446504, 0], increments: 2}
      - {action: move, nodes: lower_39.end, by: [-0.987688340595, 0.15643446504, 0], increments: 2}
    expect:
      - {check: converged}
      - {check: max_utilisation, max: 1.0}

  - name: couple
    description: Pin joints at the pulled-together nodes (alternating coupled / free regions along each arch).
    actions:
      - {action: clamp, nodes: feet, name: foot-clamps}
      - {action: join, name: coupling, a: couple_upper, b: couple_lower, type: pinned}
    expect:
      - {check: converged}

  - name: self-weight
    description: Self-weight of the plywood, last.
    actions:
      - {action: self_weight, g: [0, 0, -9.81]}
    expect:
      - {check: converged}
      - {check: reaction_sum, axis: z, value: 3902.418000, tol: 1.0e-3}
      - {check: max_utilisation, max: 1.0}
