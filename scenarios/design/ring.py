"""The ICD/ITKE Research Pavilion 2010 as published, generated from a few design parameters.

``python3 -m scenarios.design.ring`` writes ``scenarios/pavilion_published.yaml`` (the bundled file is this
script's output with its default parameters; ``tests/scenarios/test_pavilion_published.py`` checks that it is);
``python3 -m scenarios.design.ring --help`` lists the parameters, ``-o my.yaml --bow-excess 0.08`` writes a
variant. Nothing is random: the same parameters give the same text, byte for byte.

The pattern. ``strips`` radial strips (80) of ``strip_length`` (10 m) are laid flat on radii from the inner
foot ring (``r_inner``) and pushed in to the outer one (``r_outer``); strips 2p and 2p+1 are pair p (strip a
at 360 p / pairs degrees, strip b ``pair_spread`` pitches further on: 0, the same radius). Each strip is a chain of parts spliced rigidly end
to end: an inner foot, ``pieces`` parts between ``pieces + 1`` connections, an outer foot. The two strips of
a pair are bolted together at every connection. Between two connections one strip's part is the **bow**,
``bow_excess`` longer than its neighbour's part, the **string**: the bow bulges and pushes the two bolts
apart, the string holds them (tension), and bow and string swap at every connection (strip a's bows are
its parts 1, 3, 5, strip b's its parts 2, 4, 6). A string has ``string_segments`` segments, bows and feet
``segments`` each.

The connections shift around the ring: connection k of pair p sits at arc length

    t_k(p) = t_k + shift sin(2 pi p / pairs + (k + 1/2) phase)

along the strips (``t_k`` equally spaced between the feet, ``phase`` the golden angle), so the parts of every
pair have their own lengths, and no two pairs are alike (a part length repeats only where two sines of the
lattice 2 pi p / pairs are equal, which needs a phase (k + 1/2) phase that is a multiple of pi / pairs: the
golden angle is none). :func:`distinct_lengths` counts them before anything is run; ``scenario-history RUN --cut-files DIR`` counts the cut shapes of a run.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
"""[rad] 2.39996: the phase step between neighbouring connections (no rational multiple of the pair pitch)."""

OUTPUT = Path(__file__).resolve().parent.parent / "pavilion_published.yaml"
"""The bundled scenario this script writes by default."""


@dataclass(frozen=True)
class Ring:
    """The design parameters (SI units). The defaults are the published figures where there are any."""

    strips: int = 80
    """Strips in the ring (published: 80); an even number, paired."""
    strip_length: float = 10.0
    """[m] length of each strip as cut (published: 10 m)."""
    r_inner: float = 1.5
    """[m] radius of the inner foot ring."""
    r_outer: float = 5.0
    """[m] radius of the outer foot ring (published: 10 m outer diameter; span r_outer - r_inner 3.5 m)."""
    thickness: float = 0.0065
    """[m] birch plywood (published: 6.5 mm)."""
    width: float = 0.113
    """[m] strip width (not published: from the published 400 kg, 80 x 10 m x 6.5 mm x 680 kg/m3)."""
    pieces: int = 6
    """Parts between the first and last connection of a strip (bows and strings alternating): even."""
    foot_inner: float = 1.2
    """[m] mean length of the inner foot part (from the foot to the first connection)."""
    foot_outer: float = 1.6
    """[m] mean length of the outer foot part."""
    bow_excess: float = 0.06
    """[m] how much longer a bow is than its string between the same two connections."""
    shift: float = 0.15
    """[m] amplitude of the connections' shift along the strips around the ring."""
    phase: float = GOLDEN_ANGLE
    """[rad] phase step of the shift from one connection to the next along a strip."""
    segments: int = 10
    """Segments of each bow and foot part (the resolution; the test run uses fewer: :func:`fast_overrides`)."""
    string_segments: int = 2
    """Segments of each string part (1, a straight chord between its bolts, does not solve: see the header)."""
    pair_spread: float = 0.0
    """Strip b's angle past strip a's, in pitches of the pairs (0: both on the pair's radius, face to face;
    0.5: the strips evenly spaced round the ring, each pair pulled together by straps)."""

    def check(self) -> None:
        """ValueError naming the parameter when the pattern cannot be built."""
        if self.strips < 4 or self.strips % 2:
            raise ValueError(f"strips: an even number of at least 4, got {self.strips}")
        if self.pieces < 2 or self.pieces % 2:
            raise ValueError(f"pieces: an even number of at least 2, got {self.pieces}")
        if not 0 < self.r_inner < self.r_outer:
            raise ValueError(f"r_inner, r_outer: 0 < r_inner < r_outer, got {self.r_inner}, {self.r_outer}")
        if self.strip_length <= self.r_outer - self.r_inner:
            raise ValueError(f"strip_length: longer than the span {self.r_outer - self.r_inner} m, got "
                             f"{self.strip_length}")
        if min(self.segments, self.string_segments) < 1:
            raise ValueError("segments, string_segments: at least 1")
        lengths = part_lengths(self)
        if lengths.min() <= 0.1:
            raise ValueError(f"shift, bow_excess, foot lengths: a part of {lengths.min():.3f} m; at least 0.1 m")


def connections(ring: Ring) -> tuple[np.ndarray, np.ndarray]:
    """(pairs, pieces + 1) [m] arc length of each connection from the inner foot, along strip a and strip b.

    The connections' mean places t_k(p) (shifted around the ring), then half the bow excess either way:
    strip a's part k (between connections k-1 and k, k = 1 .. pieces) is the bow when k is odd."""
    pairs = ring.strips // 2
    k = np.arange(ring.pieces + 1)
    t0 = ring.foot_inner + k * (ring.strip_length - ring.foot_inner - ring.foot_outer) / ring.pieces
    theta = 2.0 * np.pi * np.arange(pairs)[:, None] / pairs
    t = t0[None, :] + ring.shift * np.sin(theta + (k[None, :] + 0.5) * ring.phase)
    d = np.where(k % 2 == 0, -0.5, 0.5) * ring.bow_excess  # s_a - s_b at connection k
    return t + d / 2, t - d / 2


def part_lengths(ring: Ring) -> np.ndarray:
    """(strips, pieces + 2) [m] each part's length, strips in ring order (pair p: 2p a, 2p+1 b), parts from
    the inner foot (0) to the outer foot (pieces + 1)."""
    sa, sb = connections(ring)
    out = []
    for s in (sa, sb):
        ends = np.concatenate([np.zeros((s.shape[0], 1)), s, np.full((s.shape[0], 1), ring.strip_length)], 1)
        out.append(np.diff(ends, axis=1))
    return np.stack(out, axis=1).reshape(ring.strips, ring.pieces + 2)


def roles(ring: Ring) -> np.ndarray:
    """(strips, pieces + 2) str: 'foot', 'bow' or 'string' of each part (as :func:`part_lengths`)."""
    k = np.arange(ring.pieces + 2)
    a = np.where(k % 2 == 1, "bow", "string")
    b = np.where(k % 2 == 1, "string", "bow")
    r = np.stack([a, b] * (ring.strips // 2))
    r[:, 0] = r[:, -1] = "foot"
    return r


def distinct_lengths(ring: Ring, tol: float = 1e-6) -> int:
    """How many parts differ in length by more than ``tol`` [m] (straight parts of one width: their outlines)."""
    v = np.sort(part_lengths(ring).ravel())
    return int(1 + np.count_nonzero(np.diff(v) > tol))


def rod_name(strip: int, part: int) -> str:
    """``p07a_3``: pair 7, strip a, part 3 (0 the inner foot)."""
    return f"p{strip // 2:02d}{'ab'[strip % 2]}_{part}"


def _wrap(items: list[str], indent: int, width: int = 110) -> str:
    """A flow list of selectors over several lines, at most ``width`` characters each."""
    lines, line = [], ""
    for it in items:
        piece = it + ", "
        if line and len(" " * indent + line + piece) > width:
            lines.append(line.rstrip())
            line = ""
        line += piece
    lines.append(line.rstrip(", "))
    pad = "\n" + " " * indent
    return "[" + pad.join(lines) + "]"


def _f(x: float) -> str:
    """A coordinate to 1 um (the cut files' resolution): '3.141593'."""
    s = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


HEADER = """\
# ICD/ITKE Research Pavilion 2010 as published: 10 m strips, bows and strings, connections that shift.
# GENERATED by scenarios/design/ring.py ({params}); do not edit by hand:
# change the parameters and run `python3 -m scenarios.design.ring` (docs/scenarios.md, "The ring as published").
#
# PUBLISHED: 80 strips of 6.5 mm birch plywood, 10 m long, cut into segments for transport; more than 500
#   geometrically unique parts; every segment either tensile or bending, each tensile segment holding the
#   adjoining bending one; connection points that change along the structure; span 3.5 m, a torus of 10 m
#   outer diameter; about 400 kg.
# CHOSEN HERE (not published), and why:
#   - feet on rings of r = {r_inner} m and {r_outer} m: the 10 m diameter and the 3.5 m span at the feet;
#   - width {width} m from the mass: {strips} x {strip_length} m x {width} m x {thickness} m x 680 kg/m3 = {mass:.1f} kg;
#   - strips 2p and 2p+1 are pair p, laid on one radius (every 360/{pairs} deg) and bolted together (single
#     pinned bolts at the centrelines) at {conns} connections; the pairs stand side by side on the foot rings,
#     held by them (nothing links two pairs). Laid half a pitch apart (pair_spread 0.5) and strapped
#     together, the pairs lean inward under their own weight (at 3 segments a part: to r = 0.26 m, 1.24 m
#     inside the inner foot ring), so here a pair's strips start on one radius, in one place in the model;
#   - each strip is {parts} parts spliced rigidly: an inner foot (about {foot_inner} m), {pieces} parts between
#     connections, an outer foot (about {foot_outer} m). Between two connections one strip's part is the BOW,
#     {bow_excess} m longer than its neighbour's, the STRING; they swap at every connection (strip a: bows
#     at parts 1, 3, 5; strip b: at 2, 4, 6), so bow and string alternate along a strip and between neighbours;
#   - a string has {string_segments} segments, a bow or a foot {segments}. A string of one segment (a straight chord
#     between its bolts, with no hinge and so no bending stress of its own) does not solve here: the straps'
#     stage fails at its first increment. With hinges a string bends with its bows: see SIMULATED;
#   - the connections shift around the ring: connection k of pair p at t_k + {shift} m sin(2 pi p / {pairs}
#     + (k + 1/2) x {phase:.5f}) along the strip (golden-angle phase), so every pair differs from every other and
#     the parts have {distinct} distinct lengths among {nparts} (straight parts: distinct outlines);
#   - feet pinned with the twist held while the strips are bent (a fork), then clamped as bent.
# WHAT CANNOT ALL HOLD AT ONCE: a 10 m strip over a 3.5 m span is an elastica whose ends lean back past the
#   vertical: it rises high (the published figures give no height) and bulges beyond its own feet, into the ring's
#   middle and outside the 10 m diameter. This scene keeps the published length, span and diameter and shows
#   what follows by computation: the stage table's height and utilisation, every stage's clearance (the
#   clash report), and benchmarks/pavilion_published.py (the rise, how far the strips reach inside the inner
#   and outside the outer foot ring, the bows' and strings' stresses).
# Contact is off: the two strips of a pair lie on one centreline and are bolted there, so a pair shares
#   one place along its length by design (the clash report names every pair; {nbolts} bolts), and contact
#   would refuse the first state. Every stage still
#   computes its clearance and warns of the clashes.
{simulated}#
# Material: birch plywood (Handbook of Finnish Plywood, 2002, characteristic values for 6.5 mm) with EN 1995-1-1
# design data (k_mod service class 2, gamma_M 1.2); straps: EA 1e4 N, massless, removed.
# Not in this scene: wind. The pairs stand unlinked, and they do not carry EN 1991-1-4's peak velocity
#   pressure for 22.5 m/s, terrain III, 3.5 m (405 Pa, pressure coefficient 1, along +x): appended as a stage
#   (`python3 benchmarks/pavilion_published.py --wind --segments 3`) it fails at 21 % of it (87 Pa), the
#   pairs carried 2.6 m downwind; linking neighbouring pairs is what the published ring has and this one lacks.
"""

SIMULATED = """\
#
# SIMULATED (run-scenario pavilion_published.yaml: {segments} segments per bow and foot, 2 per string, 27 s here;
#   `python3 benchmarks/pavilion_published.py RUN.h5` measures all of this from the stored run):
#   - height 3.80 m under self-weight (3.97 m as bent, before the bolts); the strips reach 0.40 m inside the
#     inner foot ring (to r = 1.10 m) and 0.67 m outside the outer one (to r = 5.67 m, 11.3 m across): the
#     published 10 m diameter holds at the feet only;
#   - bows: all 240 are classed bending (25.7 to 60.9 MPa), every one compressed (-0.07 to -0.44 MPa);
#     strings: every one of the 240 pulls (+0.04 to +0.43 MPa) while its bows push, but its hinges bend with
#     them (up to 8.5 MPa, a median 16 times its tension), so the per-rod summary (bending where the peak
#     bending stress exceeds the mean axial stress) classes 7 strings tensile and 233 bending: the bow holds
#     its string taut, yet no plywood segment here is purely tensile;
#   - utilisation 1.21 characteristic, 2.39 design (EN 1995-1-1, permanent, k_mod 0.6, gamma_M 1.2, the
#     interaction of bending and axial force governs): 10 m strips of 6.5 mm bent over 3.5 m with 6 cm bows
#     exceed the strength by their prestress alone;
#   - clearance -6.5 mm at every stage (a pair's two strips in one place: contact off, above);
#   - 640 parts in 80 strips, 640 distinct outlines, 640 distinct parts with their holes (scenario-history
#     RUN --cut-files DIR); 399.6 kg.
"""


NOT_SIMULATED = """\
#
# SIMULATED: not for these parameters (the bundled ring's figures are in scenarios/pavilion_published.yaml);
#   run this file and measure it: python3 benchmarks/pavilion_published.py RUN.h5
"""


def scenario_text(ring: Ring) -> str:
    """The scenario's YAML text for the given parameters."""
    ring.check()
    lengths = part_lengths(ring)
    sa, sb = connections(ring)
    pairs = ring.strips // 2
    nparts = ring.pieces + 2
    role = roles(ring)
    mass = ring.strips * ring.strip_length * ring.width * ring.thickness * 680.0
    changed = {f.name: getattr(ring, f.name) for f in fields(ring) if getattr(ring, f.name) != f.default}
    params = "default parameters" if not changed else ", ".join(f"{k}={v}" for k, v in changed.items())
    out = [HEADER.format(params=params, mass=mass, conns=ring.pieces + 1, parts=nparts, pairs=pairs,
                         distinct=distinct_lengths(ring), nparts=ring.strips * nparts,
                         nbolts=pairs * (ring.pieces + 1), simulated=SIMULATED.format(segments=ring.segments) if not changed else NOT_SIMULATED,
                         **asdict(ring))]
    out.append("name: pavilion_published\n")
    out.append(f"description: ICD/ITKE Research Pavilion 2010 as published ({ring.strips} strips of "
               f"{ring.strip_length:g} m in bow-and-string pairs, connections shifting around the ring).\n\n")
    out.append("materials:\n"
               "  birch_plywood: {E: 10.97e9, G: 0.62e9, density: 680, strength: 50.9e6,\n"
               "                  k_mod: {permanent: 0.6, long: 0.7, medium: 0.8, short: 0.9, instantaneous: 1.1},\n"
               "                  gamma_M: 1.2, f_m_k: 50.9e6, f_t_k: 40.0e6, f_c_k: 30.0e6, f_v_k: 9.5e6, k_m: 1.0}\n"
               "  strap: {E: 0.2e9, density: 0}\n"
               "sections:\n"
               f"  strip: {{type: rectangle, b: {_f(ring.width)}, t: {_f(ring.thickness)}}}\n"
               "  webbing: {type: area, A: 5.0e-5}\n\n")
    out.append("geometry:\n  rods:   # laid flat on radii from the inner foot ring; parts 0 and "
               f"{nparts - 1} are the feet; start/end: radius along the strip's radial line\n")
    first = True
    for j in range(ring.strips):
        p, side = divmod(j, 2)
        s = sa[p] if side == 0 else sb[p]
        ang = 2.0 * np.pi * (p + ring.pair_spread * side) / pairs
        c, sn = math.cos(ang), math.sin(ang)
        ends = np.concatenate([[0.0], s, [ring.strip_length]]) + ring.r_inner
        out.append(f"    # strip {j} ({rod_name(j, 0)[:4]}, {math.degrees(ang):g} deg): connections at "
                   + ", ".join(_f(v) for v in s) + " m from its inner foot\n")
        for k in range(nparts):
            r0, r1 = ends[k], ends[k + 1]
            seg = ring.string_segments if role[j, k] == "string" else ring.segments
            line = (f"line: {{start: [{_f(r0 * c)}, {_f(r0 * sn)}, 0], end: [{_f(r1 * c)}, {_f(r1 * sn)}, 0]}}, "
                    f"segments: {seg}}}")
            if first:
                out.append("    - &part {name: " + rod_name(0, 0) + ", material: birch_plywood, section: strip, "
                           "rest: straight, normal: [0, 0, 1],\n")
                out.append(f"               {line}   # {role[j, k]}, {_f(lengths[j, k])} m\n")
                first = False
            else:
                out.append(f"    - {{<<: *part, name: {rod_name(j, k)}, {line}   # {role[j, k]}, "
                           f"{_f(lengths[j, k])} m\n")
    rods = [[rod_name(j, k) for k in range(nparts)] for j in range(ring.strips)]
    inner = [r[0] + ".start" for r in rods]
    outer = [r[-1] + ".end" for r in rods]
    splice_a = [r[k] + ".end" for r in rods for k in range(nparts - 1)]
    splice_b = [r[k + 1] + ".start" for r in rods for k in range(nparts - 1)]
    conn_a = [rods[2 * p][k] + ".end" for p in range(pairs) for k in range(ring.pieces + 1)]
    conn_b = [rods[2 * p + 1][k] + ".end" for p in range(pairs) for k in range(ring.pieces + 1)]
    out.append("\nnode_sets:\n")
    for name, items, note in (
            ("inner_feet", inner, ""), ("outer_feet", outer, ""),
            ("splice_a", splice_a, "  # each part's end, spliced to the next part's start (splice_b)"),
            ("splice_b", splice_b, ""),
            ("conn_a", conn_a, f"  # the {ring.pieces + 1} connections of each pair: strip a's node, strip b's "
                               "(conn_b), pair by pair"),
            ("conn_b", conn_b, "")):
        out.append(f"  {name}:{note}\n    {_wrap(items, 5)}\n")
    out.append(f"  crown: {rods[0][nparts // 2]}.start\n")
    out.append(STAGES.format(factor=repr(ring.r_outer / (ring.r_inner + ring.strip_length)),
                             span=_f(ring.r_outer - ring.r_inner), r_outer=_f(ring.r_outer),
                             weight=f"{mass * 9.81:.2f}"))
    return "".join(out)


STAGES = """
# Contact is off (see the header): the clearance of every stage is still computed and its clashes reported.
contact: {{enabled: false}}

solver:
  method: newton
  tol: 1.0e-8
  max_iter: 300
  options: {{axial_continuation: false}}

recording:
  record_every: 0

stages:
  - name: lay-flat
    description: Parts spliced into strips, laid flat on radii; feet pinned on the foot rings, twist held.
    actions:
      - {{action: join, name: splices, a: splice_a, b: splice_b, type: rigid}}
      - {{action: pin, nodes: [inner_feet, outer_feet], twist: fixed, name: feet}}
    expect:
      - {{check: converged}}
      - {{check: max_displacement, max: 1.0e-9}}

  - name: bend
    description: Outer feet pushed radially in to r = {r_outer} m (span {span} m); every strip buckles up into an arch.
    actions:
      - {{action: imperfection, nodes: all, each_rod: true, direction: [0, 0, 1], amplitude: 0.05}}
      - {{action: move, nodes: outer_feet, scale: {{factor: {factor}, centre: [0, 0, 0], axes: xy}}, increments: 6}}
    expect:
      - {{check: converged}}

  - name: pull-together
    description: Feet clamped as bent; ratchet straps pull each connection of strip a to strip b's, to 5 mm.
    actions:
      - {{action: clamp, nodes: [inner_feet, outer_feet], name: foot-clamps}}
      - {{action: cable, name: ties, a: conn_a, b: conn_b, material: strap, section: webbing, length: 0.005, increments: 4}}
    expect:
      - {{check: converged}}

  - name: couple
    description: One bolt at every connection (a pin joint); the straps are removed. The bows bulge, the strings pull.
    actions:
      - {{action: join, name: bolts, a: conn_a, b: conn_b, type: pinned}}
      - {{action: remove, name: ties}}
    expect:
      - {{check: converged}}

  - name: self-weight
    description: Self-weight of the plywood.
    actions:
      - {{action: self_weight, g: [0, 0, -9.81]}}
    expect:
      - {{check: converged}}
      - {{check: reaction_sum, axis: z, value: {weight}, tol: 0.05}}
"""


def fast_overrides(ring: Ring = Ring(), segments: int = 3) -> list[str]:
    """The ``--set`` overrides that run the generated scenario with ``segments`` per bow and foot part (one
    per rod entry: the generated file lists its rods explicitly)."""
    role = roles(ring).ravel()
    return [f"geometry.rods.{i}.segments={segments}" for i in range(role.size) if role[i] != "string"]


if __name__ == "__main__":
    from .cli import main

    raise SystemExit(main())
