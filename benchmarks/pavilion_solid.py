"""The pavilion as solids: the bundled ring (contact off, its strips overlap) laid in two layers with
contact on, run stage by stage; per stage the clearance, the utilisation, the iterations and the time,
and where each stage's peak utilisation sits with the contact forces there.

The bundled ring cannot switch contact on as it is: at the inner feet (r = 1.5 m) its strips stand 118 mm
apart centre to centre, 160 mm wide, and a bolt joins two centrelines. This script writes the variant
that is clash-free by construction and measures what that costs (the scenario in memory, written beside
the output; scenarios/pavilion.yaml is not changed):

- one family of strips (``--outer``: odd by default) is the outer layer of the ring (the convex side of
  every arch), the other the inner one; laid flat, the outer strips lie ``--lift`` above the inner ones,
  their feet ``--offset`` further in and out, and each is ``offset x 3.0 rad`` longer (the outer of two
  arches ``offset`` apart turning through about 172 degrees; ``--extra`` another length, ``--parts`` one
  per part), so that as arches the layers are ``offset`` apart at the feet; ``--ground`` lowers the outer
  strips' feet to the foot rings while they are bent (by default they stay ``lift`` above them);
- the bolts join the strips at their faces (``at: faces``: a thickness apart);
- the straps pull the connection points to ``--strap`` (0.05 m as bundled);
- contact on (activation ``--activation`` of the thickness, ``--fibres`` lines across a ribbon),
  Newton's ``contact_first`` option; ``--foot-width`` gives the inner-foot parts (e1, o1) a section of
  their own;
- the self-weight check follows the longer outer strips (and narrower feet).

    python benchmarks/pavilion_solid.py                    # 20 segments per strip (the test run's)
    python benchmarks/pavilion_solid.py --segments 12      # the bundled 60 per strip
    python benchmarks/pavilion_solid.py --outer even --strap 0.10   # holds at 20 segments per strip
    python benchmarks/pavilion_solid.py --peaks out.h5     # where the peaks of a written run sit

Measured 2026-12-16 (2-core machine shared with other jobs, load 3-5: wall times are loose); per stage
lay-flat / bend / pull-together / couple / self-weight / lamp / damp, "x" a stage not reached (a failed
utilisation check stops the run), 20 segments per strip unless said:

| variant | min clearance [mm] | max utilisation | iterations | wall |
|---|---|---|---|---|
| bundled, contact off | -6.5 / -6.3 / -6.2 / -5.0 / -5.5 / -6.5 / -6.4 | 0 / .495 / .758 / .815 / .821 / .892 / .419 | 0/56/61/10/11/14/7 | 5 s |
| bundled, contact off, 60 segments | -6.5 in every stage | 0 / .496 / .809 / .876 / .864 / .935 / .439 | 0/61/102/10/6/14/9 | 45 s |
| odd outer (the defaults) | 8.5 / 2.08 / .33 / .39 / .36 / .35 / .39 | 0 / .495 / .950 / .945 / .957 / **1.060** / .657 | 0/55/260/61/58/45/33 | 93 s |
| the defaults, 60 segments | 8.5 / 2.00 / .48 / .55 / x | 0 / .496 / **1.451** / **1.171** / x | 0/52/251/64 | 174 s |
| odd outer, extra length 19.5 mm | 8.5 / 2.08 / .33 / .39 / .37 / .35 / .40 | 0 / .495 / .963 / .946 / .942 / **1.052** / .643 | 0/55/221/56/11/122/22 | 319 s |
| odd outer, extra length 9 mm | 8.5 / 1.75 / .33 / .40 / .38 / .35 / .40 | 0 / .495 / **1.311** / .944 / .943 / **1.036** / .628 | 0/54/239/73/10/42/29 | 312 s |
| odd outer, offset 12 mm | 8.5 / 5.06 / .33 / (stopped) | 0 / .495 / **1.006** | 0/55/254 | 201 s |
| odd outer, feet lowered (``--ground``) | 8.5 / .80 / .37 / .27 / .25 / .19 / .31 | 0 / .495 / **1.025** / .877 / .868 / **1.149** / .587 | 0/55/251/113/14/259/18 | 437 s |
| odd outer, parts -15.9, 5.1, 6.3, 4.0, -9.8 mm | 8.5 / .65 / .32 / .38 / x | 0 / .495 / **1.040** / **1.291** / x | 0/118/382/114 | 131 s |
| the same, straps 0.10 m | 8.5 / .65 / .29 / .37 / x | 0 / .495 / .916 / **1.249** / x | 0/118/102/56 | 50 s |
| odd outer, feet 110 mm wide | 14.3 / 5.3 / (pull-together > 13 min, stopped) | 0 / .492 | 0/54 | |
| even outer | 8.5 / 1.89 / .36 / .39 / .38 / .37 / .44 | 0 / .494 / **1.163** / .923 / .933 / .946 / .481 | 0/51/185/78/14/14/10 | 89 s |
| even outer, feet 110 mm wide | 14.3 / 3.6 / .36 / .39 / x | 0 / .492 / **1.159** / **1.256** / x | 0/58/176/23 | 102 s |
| **even outer, straps 0.10 m** | 8.5 / 1.89 / .52 / .40 / .39 / .38 / .45 | 0 / .494 / .715 / .869 / .882 / .937 / .450 | 0/51/87/39/13/15/10 | 46 s |
| even outer, straps 0.10 m, parts -16.4, 7.0, 5.4, 4.1, -10.3 mm | 8.5 / .65 / .31 / .39 / x | 0 / .494 / .759 / **1.078** / x | 0/127/123/148 | 81 s |
| even outer, straps 0.10 m, 60 segments | 8.5 / 1.97 / .60 / (.62) / x | 0 / .496 / .769 / not converged / x | 0/52/97/3900 | 1512 s in couple |
| even outer, straps 0.07 m, 60 segments | 8.5 / 1.97 / .54 / (couple unfinished after 12 min) | 0 / .496 / **1.018** | 0/52/151 | |

What the runs show (``--peaks``, and the foot reactions and axial forces in the written runs):

- The outer layer's inner-foot part (o1, 1 m from the clamped foot to its first bolt) is too long: its
  foot stays ``lift`` (15 mm) above the ring, the strip stands vertical there, and it is ``extra / 7.05``
  longer while that part turns the other way (+7 degrees, so the outer layer wants it 1 mm shorter, not
  longer). It buckles: about 800 N of compression in o1 and as much tension in e1 (the inner feet's vertical
  reactions +-790 N at 20 segments, +-890 N at 60; +-80 to 100 N in the bundled ring), the Euler load of a
  1 m part clamped at one end and held at the other (2.05 pi^2 EI / L^2 = 813 N, EI = 40.2 N m^2). It bows
  0.1 m inwards and bears on the inner layer right above the clamp. The force hardly changes with the
  extra length (790, 775, 753 N for 27, 19.5, 9 mm: a buckled strut carries its Euler load whatever its
  excess) and halves (+-430 N) when the lift and the part's turn are paid back in o1's length; with the
  even strips outer and their lengths paid back the same way (``--parts``) the feet carry +-100 N as in the
  bundled ring, but the longer bulging e2 loads splice 2 to 1.08, so the layout chosen keeps the lengths.
- Why the peak grows with resolution (0.95 at 20 segments, 1.17 at 60): that bearing is the contact
  between the layers' overlapping edges at the clamped feet (1.1 mm of face gap there: 9 mm apart
  radially, but the strips' planes turned 4.5 degrees), a wedge closing within the first segment. Contact
  acts at the ribbons' vertices (two fibres: the edges), so the force sits at the clamp node and the first
  free one in the proportion of where along that first segment the strips meet. At 20 segments (0.25 m
  segments) 245 N go into the clamp node and 34 N to the first free node; at 60 (0.084 m) 280 N and 388 N:
  the force moves onto the strip, one segment above its clamp, and the moment there rises with it (weak
  axis 40 N m at s = 0.25 m at 20 segments, 60 N m at s = 0.167 m at 60: utilisation 1.17 at o1, the
  second node above the foot, couple stage). A buckled strut pressed by a point force next to its clamp
  has no resolution-independent peak in this model; the layout must keep the layers apart there.
- The straps at 0.05 m drag the layers over each other at every connection before the bolts exist (no
  contact is excluded there yet; a strip's edge props the other up, 41 mm above it at 60 segments, and one
  strap pulls 1110 N, against at most 202 N in the bundled ring): 1.45 at 60 segments, 0.95 at 20. Straps to
  0.10 m stop before the strips overlap much, and the bolts close the rest: at 20 segments per strip in
  39 iterations; at 60 the bolts' closing of 0.10 m in one step did not converge (12 cut-backs, 3900
  iterations, 0 % of the step), so the ring that holds at 60 segments per strip is not found yet: the
  bolts would need to close in increments, or the straps to end nearer.
- The two layers cannot both keep the bundled ring's bends: each pair has one bending segment that bulges
  (0.05 m longer than its neighbour's), the even strips' second part, by 59 mm towards the convex side on
  the inner leg, and the odd strips' fourth, by about 9 mm on the outer leg. With the odd strips outer,
  the bulging e2 runs into o2 (218 N at mid-part; e2 reaches 1.25 once o1 no longer buckles); with the
  even strips outer, e2 bulges freely, and o4 meets e4 where the bulge is small. Hence even outer.
- Narrower inner feet (110 mm) keep the layers apart at r = 1.5 m, but the strips lean in to r = 1.33 m
  (pitch 104 mm), they still touch (130 N at the first nodes), and the narrow part, bent by its
  neighbours, reaches 1.26 at s = 0.75 m (e1, weak axis 48 N m).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys
import tempfile
import time

import h5py

ROOT = pathlib.Path(__file__).resolve().parent.parent
YAML = ROOT / "scenarios" / "pavilion.yaml"
PARTS = {"e": {"e1": 1.0, "e2": 1.40, "e3": 1.35, "e4": 1.35, "e5": 1.95},  # [m] the parts as bundled
         "o": {"o1": 1.0, "o2": 1.35, "o3": 1.35, "o4": 1.40, "o5": 1.95}}
L, R_IN, R_OUT, TURN = 7.05, 1.5, 5.0, 3.0  # strip [m], feet [m], an arch's turn [rad]
B, T, RHO = 0.16, 0.0065, 680.0  # the strips' width, thickness [m], density [kg/m3]


def solid_text(offset: float, lift: float, activation: float, outer: str = "o", foot_width: float = B,
               strap: float = 0.05, fibres: int = 2, extra: float | None = None, ground: bool = False,
               parts: tuple[float, ...] | None = None) -> str:
    """pavilion.yaml in two layers with contact on (see the module docstring); ``outer`` the outer layer
    ("o" odd, "e" even strips), ``foot_width`` [m] the inner-foot parts' (e1, o1) width, ``strap`` [m] the
    straps' length, ``fibres`` the ribbons' contact lines across their width, ``extra`` [m] how much longer
    the outer strips are (default ``offset x 3.0``); ``ground``: the outer layer's feet are lowered by
    ``lift`` to the foot rings while the strips are bent (otherwise they stay ``lift`` above them); ``parts``
    [m] how much longer each of the outer strips' five parts is (instead of ``extra`` shared by length)."""
    text = YAML.read_text()
    if foot_width != B:  # the inner-foot parts e1, o1 of their own section
        foot = [
            ("  strip: {type: rectangle, b: 0.16, t: 0.0065}",
             f"  strip: {{type: rectangle, b: 0.16, t: 0.0065}}\n  strip_foot: {{type: rectangle, b: {foot_width:g}, "
             "t: 0.0065}"),
            ("<<: *strip", "<<: *strip, section: strip"),
            ("material: birch_plywood, section: strip, segments: 12,",
             "material: birch_plywood, section: strip_foot, segments: 12,"),
            ("{name: o1, line: {start: [1.5, 0, 0], end: [2.5, 0, 0]}, <<: *strip, section: strip,",
             "{name: o1, line: {start: [1.5, 0, 0], end: [2.5, 0, 0]}, <<: *strip, section: strip_foot,"),
        ]
        for old, new in foot:
            if old not in text:
                raise SystemExit(f"pavilion.yaml has changed: {old[:60]!r} not found; update this script")
            text = text.replace(old, new)
    extra = offset * TURN if extra is None else extra
    if parts is None:
        parts = tuple(length * extra / L for length in PARTS[outer].values())
    extra = sum(parts)
    r, lines = R_IN - offset, {}
    for (name, length), more in zip(PARTS[outer].items(), parts):
        lines[name] = (r, r + length + more)
        r += length + more
    factor = (R_OUT + offset) / r

    def shift(m):
        a, b = lines[m.group(1)]
        return f"{m.group(1)}, line: {{start: [{a:.6f}, 0, {lift}], end: [{b:.6f}, 0, {lift}]}}"

    text, n = re.subn(rf"({outer}\d), line: \{{start: \[[\d.]+, 0, 0\], end: \[[\d.]+, 0, 0\]\}}", shift, text)
    if n != 5:
        raise SystemExit(f"pavilion.yaml has changed: expected the five {outer} strip parts")
    inner = "e" if outer == "o" else "o"
    word = {"e": "even", "o": "odd"}
    steps = [
        ("  outer_feet: [e5_*.end, o5_*.end]", "  outer_feet: [e5_*.end, o5_*.end]\n  outer_even: [e5_*.end]\n"
                                               "  outer_odd: [o5_*.end]"),
        ("      - {action: move, nodes: outer_feet, scale: {factor: 0.5847953216374269, centre: [0, 0, 0], axes: xy}, "
         "increments: 4}",
         f"      - {{action: move, nodes: outer_{word[inner]}, scale: {{factor: 0.5847953216374269, centre: [0, 0, 0], "
         "axes: xy}, increments: 4}\n"
         f"      - {{action: move, nodes: outer_{word[outer]}, scale: {{factor: {factor:.12f}, centre: [0, 0, 0], "
         "axes: xy}, increments: 4}" + (
             f"\n      - {{action: move, nodes: [{outer}1_*.start, {outer}5_*.end], by: [0, 0, {-lift:g}], increments: 4}}"
             if ground else "")),
        ("contact: {enabled: false}", f"contact: {{activation: {activation}}}" if fibres == 2 else
         f"contact: {{activation: {activation}, fibres: {fibres}}}"),
        ("material: strap, section: webbing, length: 0.05,", f"material: strap, section: webbing, length: {strap:g},"),
        ("  options: {axial_continuation: false}", "  options: {axial_continuation: false, contact_first: true}"),
        ("type: pinned}", "type: pinned, at: faces}"),
    ]
    for old, new in steps:
        if old not in text:
            raise SystemExit(f"pavilion.yaml has changed: {old[:60]!r} not found; update this script")
        text = text.replace(old, new)
    # the self-weight reaction: 40 strips of each layer, the outer ones longer, the inner-foot parts narrower
    length = {"e": L, "o": L}
    length[outer] = L + extra
    foot = {k: PARTS[k][f"{k}1"] + (parts[0] if k == outer else 0.0) for k in "eo"}
    area = sum(40 * ((length[k] - foot[k]) * B + foot[k] * foot_width) * T for k in "eo")
    weight = area * RHO * 9.81
    text, k = re.subn(r"\{check: reaction_sum, axis: z, value: [\d.]+, tol: 0.01\}",
                      f"{{check: reaction_sum, axis: z, value: {weight:.2f}, tol: 0.01}}", text)
    text = text.replace("      - {check: converged}\n", "      - {check: converged}\n      - {check: no_clash}\n")
    return text


def peaks(path: pathlib.Path) -> list[str]:
    """Per stage, where the largest utilisation sits (hinge or splice; rod; arc from the rod's start; r, z)
    and the contact forces there: the largest at a node of that rod, their sum over the rod, the largest
    anywhere."""
    import numpy as np

    out = []
    with h5py.File(path, "r") as f:
        m = f["model"]
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in m["rod_names"][()]]
        rod_nodes = m["rod_nodes"][()]
        hinge_nodes, hinge_rod = m["hinge_nodes"][()], m["hinge_rod"][()]
        node_rod = np.full(m["node_positions0"].shape[0], -1)
        for r, row in enumerate(rod_nodes):
            node_rod[row[row >= 0]] = r
        for key, g in f["stages"].items():
            fi = g["final"]
            if "hinge_utilisation" not in fi:
                continue
            x = fi["positions"][()][: node_rod.size]
            hu = fi["hinge_utilisation"][()]
            ju = fi["joint_utilisation"][()] if "joint_utilisation" in fi else np.zeros(0)
            if ju.size and np.nanmax(ju) > np.nanmax(hu):
                j = int(np.nanargmax(ju))
                node, kind, u = int(g["model/joint_nodes"][j, 1]), "splice", float(ju[j])
            else:
                h = int(np.nanargmax(hu))
                node, kind, u = int(hinge_nodes[h, 1]), "hinge", float(hu[h])
                mom = fi["hinge_moment"][h] if "hinge_moment" in fi else None
            r = int(node_rod[node])
            row = rod_nodes[r][rod_nodes[r] >= 0]
            arc = float(np.linalg.norm(np.diff(x[row[: int(np.flatnonzero(row == node)[0]) + 1]], axis=0),
                                       axis=1).sum())
            word = (f"{key.split('_', 1)[1]:14s} {u:.3f} at {kind} {names[r]} s={arc:.3f} m "
                    f"(r={np.hypot(*x[node, :2]):.3f}, z={x[node, 2]:.3f})")
            if kind == "hinge" and mom is not None:
                word += f" M=({mom[0]:.1f}, {mom[1]:.1f}, {mom[2]:.1f}) N m"
            if "contact_force" in fi:
                F = np.linalg.norm(fi["contact_force"][()], axis=1)
                on = row[F[row] > 0]
                at = row[int(np.argmax(F[row]))]
                near = np.abs(np.flatnonzero(row == at)[0] - np.flatnonzero(row == node)[0])
                word += (f"; contact on {names[r]}: max {F[row].max():.1f} N ({near} nodes from the peak), "
                         f"sum {F[row].sum():.1f} N at {on.size} nodes; anywhere max {F.max():.1f} N")
            out.append(word)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--segments", type=int, default=4, help="segments per strip part (5 parts a strip; 12 bundled)")
    p.add_argument("--offset", type=float, default=0.009, help="[m] the layers' distance at the feet")
    p.add_argument("--lift", type=float, default=0.015, help="[m] the odd strips above the even ones, laid flat")
    p.add_argument("--activation", type=float, default=0.1, help="the barrier's reach, a fraction of t")
    p.add_argument("--outer", choices=("odd", "even"), default="odd", help="the outer layer's strips")
    p.add_argument("--foot-width", type=float, default=B, help="[m] the inner-foot parts' (e1, o1) width")
    p.add_argument("--strap", type=float, default=0.05, help="[m] the straps' length (pull-together)")
    p.add_argument("--fibres", type=int, default=2, help="the ribbons' contact lines across their width")
    p.add_argument("--extra", type=float, default=None, help="[m] the outer strips' extra length (offset x 3.0)")
    p.add_argument("--ground", action="store_true", help="lower the outer layer's feet by --lift while bending")
    p.add_argument("--parts", default=None, help="[mm] the outer strips' five parts' extra lengths, e.g. -1,5,6,4,5")
    p.add_argument("--peaks", metavar="H5", default=None, help="only report where the peaks sit in a written run")
    p.add_argument("-o", "--out", default=None, help="HDF5 output (default: a temporary folder)")
    a = p.parse_args(argv)
    if a.peaks:
        print("\n".join(peaks(pathlib.Path(a.peaks))))
        return 0
    from sequencer import load_scenario, run

    folder = pathlib.Path(a.out).parent if a.out else pathlib.Path(tempfile.mkdtemp())
    folder.mkdir(parents=True, exist_ok=True)
    src = folder / "pavilion_solid.yaml"
    src.write_text(solid_text(a.offset, a.lift, a.activation, a.outer[0], a.foot_width, a.strap,
                                a.fibres, a.extra, a.ground,
                                None if a.parts is None else tuple(float(v) * 1e-3 for v in a.parts.split(","))))
    out = pathlib.Path(a.out) if a.out else folder / "pavilion_solid.h5"
    loaded = load_scenario(src, [f"geometry.rods.{k}.segments={a.segments}" for k in range(10)])
    t0 = time.perf_counter()
    result = run(loaded, out)
    if not result.ok:  # a failed stage: the finished ones are kept and reported
        print(f"stopped: {result.message}")
    wall = time.perf_counter() - t0
    print(f"{a.outer} strips outer, feet {a.foot_width * 1e3:g} mm wide, straps {a.strap * 1e3:g} mm, "
          f"{a.fibres} fibres, outer strips {a.parts + ' mm' if a.parts else '%g mm' % ((a.offset * TURN if a.extra is None else a.extra) * 1e3)} longer, "
          f"offset {a.offset * 1e3:g} mm, lift {a.lift * 1e3:g} mm, activation {a.activation:g}, "
          f"{5 * a.segments} segments per strip; {wall:.1f} s; {src}")
    print(f"{'stage':14s} {'passed':>6s} {'its':>5s} {'wall_s':>7s} {'clear_mm':>9s} {'max_util':>9s}  failures")
    with h5py.File(out, "r") as f:
        for key, g in f["stages"].items():
            at = g.attrs
            clear = at.get("min_clearance")
            print(f"{key.split('_', 1)[1]:14s} {str(bool(at.get('passed'))):>6s} {int(at.get('iterations', 0)):5d} "
                  f"{float(at.get('wall_s', 0)):7.1f} {float(clear) * 1e3 if clear is not None else float('nan'):9.3f} "
                  f"{float(at.get('max_utilisation', float('nan'))):9.3f}  {at.get('failures', '')}")
            if clear is not None and clear < 0:
                print("   clash:", json.loads(at.get("clearance", "{}")).get("rods"))
    print("\n".join(peaks(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
