"""The Hops components (bendform-hops), called as Grasshopper's Hops component calls them.

The requests are the JSON Hops posts to ``/solve`` (Resthopper's Schema as Hops serialises it: tolerances,
model units, data version, pointer = the component's path without its slash, one DataTree per input with
its ParamName and InnerTree, each item a {"type", "data"} whose data is JSON text: a JSON string or number,
a point's {"X", "Y", "Z"}, a curve's rhino3dm encoding), handed to the app's own request handler in
process; one test serves them over HTTP on the loopback interface. Geometry coming back is decoded with
rhino3dm and compared with run-scenario's file of the same scenario.
"""

from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

rhino3dm = pytest.importorskip("rhino3dm")
pytest.importorskip("ghhops_server")

from hops.app import BendformHops  # noqa: E402
from hops.strips import Strips, StripsError, scenario as strips_scenario  # noqa: E402
from sequencer import store  # noqa: E402
from sequencer.cli import run_scenario_main  # noqa: E402

# ------------------------------------------------------------------------------------------ Hops' JSON
TYPES = {str: "System.String", float: "System.Double", int: "System.Int32", bool: "System.Boolean"}


def item(value) -> dict:
    """One ResthopperObject as Hops serialises it (JsonConvert for values, ToJSON for geometry)."""
    if isinstance(value, rhino3dm.CommonObject):
        return {"type": f"Rhino.Geometry.{type(value).__name__}", "data": json.dumps(value.Encode())}
    if isinstance(value, rhino3dm.Point3d):
        return {"type": "Rhino.Geometry.Point3d", "data": json.dumps({"X": value.X, "Y": value.Y, "Z": value.Z})}
    if isinstance(value, rhino3dm.Vector3d):
        return {"type": "Rhino.Geometry.Vector3d", "data": json.dumps({"X": value.X, "Y": value.Y, "Z": value.Z})}
    return {"type": TYPES[type(value)], "data": json.dumps(value)}


def request(pointer: str, modelunits: str = "Meters", **inputs) -> str:
    """The body of Hops' POST /solve: a value or a list per input; None or [] leaves an input unconnected
    (Hops still sends its DataTree, with an empty InnerTree)."""
    values = []
    for name, v in inputs.items():
        items = [] if v is None else (v if isinstance(v, list) else [v])
        values.append({"ParamName": name, "InnerTree": {"{0}": [item(x) for x in items]} if items else {}})
    return json.dumps({"absolutetolerance": 0.001, "angletolerance": 1.0, "modelunits": modelunits,
                       "dataversion": 7, "algo": None, "pointer": pointer, "cachesolve": False,
                       "values": values, "warnings": [], "errors": []})


def decode(reply: dict, name: str) -> dict[str, list]:
    """{path: [decoded items]} of one output."""
    out = next(v for v in reply["values"] if v["ParamName"] == name)
    tree = {}
    for path, items in out["InnerTree"].items():
        vals = []
        for it in items:
            data = json.loads(it["data"])
            if it["type"].startswith("Rhino.Geometry.") and it["type"] not in ("Rhino.Geometry.Point3d",
                                                                               "Rhino.Geometry.Vector3d"):
                data = rhino3dm.CommonObject.Decode(data)
            vals.append(data)
        tree[path] = vals
    return tree


def xyz(curve) -> np.ndarray:
    return np.array([[p.X, p.Y, p.Z] for p in (curve.Point(i) for i in range(curve.PointCount))])


@pytest.fixture
def app(tmp_path):
    return BendformHops(tmp_path / "runs")


def solve(app, pointer, modelunits="Meters", **inputs):
    ok, text = app.solve("/solve", request(pointer, modelunits, **inputs))
    return ok, json.loads(text)


@pytest.fixture
def cli_run(tmp_path, capsys):
    def run(scenario, *extra):
        out = tmp_path / f"cli-{len(list(tmp_path.glob('cli-*.h5')))}.h5"
        code = run_scenario_main([scenario, "-o", str(out), *extra])
        return code, out, capsys.readouterr()
    return run


def cli_final(path) -> dict[str, np.ndarray]:
    _, stages = store.read_run(path)
    return {s.attrs["name"]: store.read_stage(path, s.key) for s in stages}


# ------------------------------------------------------------------------------------------ listing
def test_get_lists_the_components_with_units_and_optional_inputs(app):
    ok, text = app.query("/")
    listing = json.loads(text)
    assert ok and [c["Name"] for c in listing] == ["RunScenario", "FormFindStrips", "ReadHistory"]
    for c in listing:
        assert "metres" in c["Description"] and c["Uri"] == f"/{c['Name']}"
    ff = {i["Name"]: i for i in listing[1]["Inputs"]}
    assert ff["Curves"]["ParamType"] == "Curve" and ff["Curves"]["AtMost"] == 2147483647
    assert ff["MoveFrom"]["AtLeast"] == 0 and ff["Width"]["Default"] == 0.05 and ff["Width"]["AtLeast"] == 1
    assert ff["SelfWeight"]["Default"] is True
    ok, one = app.query("/ReadHistory")
    assert ok and json.loads(one)["Name"] == "ReadHistory"
    outs = [o["Name"] for o in listing[0]["Outputs"]]
    assert {"Curves", "Ribbons", "Utilisation", "Supports", "Reactions", "Loads", "Table", "HDF5"} <= set(outs)


# ------------------------------------------------------------------------------------------ RunScenario
def test_run_scenario_returns_the_cli_geometry(app, cli_run):
    ok, reply = solve(app, "RunScenario", Scenario="elastica", Overrides=[])
    assert ok and "errors" not in reply, reply.get("errors")
    code, out, _ = cli_run("elastica.yaml")
    assert code == 0
    cli = cli_final(out)
    names = decode(reply, "Stages")["{0}"]
    assert names == list(cli) == ["pin-ends", "buckle", "self-weight"]
    curves, util = decode(reply, "Curves"), decode(reply, "Utilisation")
    supports, reactions = decode(reply, "Supports"), decode(reply, "Reactions")
    for s, name in enumerate(names):
        (curve,) = curves[f"{{{s}}}"]
        assert isinstance(curve, rhino3dm.PolylineCurve)
        x = cli[name]["final/positions"]
        assert np.abs(xyz(curve) - x).max() <= 1e-12
        fixed = cli[name]["supports/fixed"].any(axis=1)
        got = np.array([[p["X"], p["Y"], p["Z"]] for p in supports[f"{{{s}}}"]])
        assert np.abs(got - x[fixed]).max() <= 1e-12
        r = np.array([[v["X"], v["Y"], v["Z"]] for v in reactions[f"{{{s}}}"]])
        assert np.abs(r - cli[name]["final/reactions"][fixed]).max() <= 1e-9 * max(1.0, np.abs(r).max())
        u = np.array(util[f"{{{s};0}}"])
        assert u.shape == (17,) and u[0] == u[-1] == 0.0  # no hinge at the pinned ends
        assert np.array_equal(u[1:-1], cli[name]["final/hinge_utilisation"])  # the stored combined utilisation
    # self-weight: 2.3544 N carried by the two supports, as the scenario's expect says
    r = np.array([[v["X"], v["Y"], v["Z"]] for v in reactions["{2}"]])
    assert r[:, 2].sum() == pytest.approx(2.3544, rel=1e-6)
    table = decode(reply, "Table")["{0}"]
    assert table[0].split()[:3] == ["stage", "solver", "converged"] and [t.split()[0] for t in table[2:]] == names
    (h5,) = decode(reply, "HDF5")["{0}"]
    assert h5.endswith("elastica.h5") and store.read_run(h5)[0]["complete"]


def test_run_scenario_yaml_text_overrides_and_ribbons(app, cli_run):
    import scenarios

    text = (pathlib_of(scenarios) / "strip_buckling.yaml").read_text()
    ok, reply = solve(app, "RunScenario", Scenario=text, Overrides=["geometry.rods.0.segments=20"])
    assert ok and "errors" not in reply
    # the snap-through is a warning, in run-scenario's words
    assert any(w.startswith("warning: stage 2 'above-critical': SNAPPED through") for w in reply["warnings"])
    code, out, captured = cli_run("strip_buckling.yaml", "--set", "geometry.rods.0.segments=20")
    assert code == 0
    assert "warning: stage 2 'above-critical': SNAPPED through" in captured.err
    cli = cli_final(out)["above-critical"]
    (curve,) = decode(reply, "Curves")["{2}"]
    assert np.abs(xyz(curve) - cli["final/positions"]).max() <= 1e-12
    (mesh,) = decode(reply, "Ribbons")["{2}"]
    assert isinstance(mesh, rhino3dm.Mesh) and len(mesh.Vertices) == 4 * 20 and mesh.Faces.Count == 20
    v = np.array([[mesh.Vertices[i].X, mesh.Vertices[i].Y, mesh.Vertices[i].Z] for i in range(80)]).reshape(20, 4, 3)
    x = cli["final/positions"]
    assert np.linalg.norm(v[:, 3] - v[:, 0], axis=1) == pytest.approx(np.full(20, 0.05), abs=1e-6)  # b, float32
    assert np.abs(0.5 * (v[:, 0] + v[:, 3]) - x[:-1]).max() < 1e-6  # centred on the centreline
    u = np.array(decode(reply, "Utilisation")["{2;0}"])
    assert u[1:-1] == pytest.approx(cli["final/hinge_utilisation"], abs=1e-15)
    lp, lv = decode(reply, "LoadPoints")["{2}"], decode(reply, "Loads")["{2}"]
    assert len(lp) == 1 and lv[0]["Z"] == pytest.approx(-6.1554)


def pathlib_of(module):
    import pathlib

    return pathlib.Path(module.__file__).parent


# ------------------------------------------------------------------------------------------ failures
def test_bad_yaml_returns_the_cli_error_words_and_the_server_goes_on(app, cli_run, tmp_path, monkeypatch):
    import scenarios

    text = (pathlib_of(scenarios) / "elastica.yaml").read_text().replace("action: imperfection",
                                                                         "action: imperfecton")
    ok, reply = solve(app, "RunScenario", Scenario=text, Overrides=[])
    assert not ok and reply["values"] == []
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenario.yaml").write_text(text)
    code, _, captured = cli_run("scenario.yaml")
    assert code == 2
    (err,) = reply["errors"]
    assert "imperfecton" in err and "did you mean 'imperfection'" in err
    assert err == captured.err.strip()  # the same words, file and line as run-scenario
    ok, reply = solve(app, "RunScenario", Scenario="elastica", Overrides=[])
    assert ok


def test_mechanism_and_failed_stage_are_errors_with_partial_results(app, cli_run):
    ok, reply = solve(app, "RunScenario", Scenario="elastica.yaml", Overrides=["stages.0.actions=[]"])
    (err,) = reply["errors"]
    assert not ok and "is a mechanism in this stage" in err and err.startswith("error: invalid scenario\n")
    code, _, captured = cli_run("elastica.yaml", "--set", "stages.0.actions=[]")
    assert code == 2 and err == captured.err.strip()

    ok, reply = solve(app, "RunScenario", Scenario="elastica.yaml", Overrides=["solver.max_iter=2"])
    code, _, captured = cli_run("elastica.yaml", "--set", "solver.max_iter=2")
    assert not ok and code == 1
    (err,) = reply["errors"]
    assert err.startswith("error: stage 1 'buckle' failed:") and "did not converge" in err
    assert err in captured.err
    assert decode(reply, "Stages")["{0}"] == ["pin-ends", "buckle"]  # what finished, and the failed stage


def test_bad_inputs_are_named(app):
    ok, reply = solve(app, "RunScenario", Scenario="elastica")
    assert not ok and reply["errors"] == ["Bad inputs", "missing input Overrides"]
    ok, reply = solve(app, "RunScenario", Scenario=3.0, Overrides=[])
    assert not ok and reply["errors"] == ["Scenario: expects text, got System.Double"]
    ok, reply = solve(app, "RunScenario", Scenario=["elastica", "euler"], Overrides=[])
    assert not ok and "takes one item, got 2" in reply["errors"][0]
    ok, text = app.solve("/solve", b"not json")
    assert not ok and json.loads(text)["errors"][0] == "Bad inputs"


def test_solves_are_isolated(app):
    results = {}

    def go(key, overrides):
        results[key] = solve(app, "RunScenario", Scenario="elastica", Overrides=overrides)

    threads = [threading.Thread(target=go, args=(k, ov)) for k, ov in
               (("a", []), ("b", ["geometry.rods.0.segments=8"]))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    (ha,), (hb,) = decode(results["a"][1], "HDF5")["{0}"], decode(results["b"][1], "HDF5")["{0}"]
    assert ha != hb and len(decode(results["b"][1], "Curves")["{1}"][0].ToPolyline()) == 9
    ok, serial = solve(app, "RunScenario", Scenario="elastica", Overrides=[])
    assert np.array_equal(xyz(decode(serial, "Curves")["{2}"][0]), xyz(decode(results["a"][1], "Curves")["{2}"][0]))


# ------------------------------------------------------------------------------------------ ReadHistory
def test_read_history_scrubs_frames(app):
    ok, reply = solve(app, "RunScenario", Scenario="elastica", Overrides=[])
    (h5,) = decode(reply, "HDF5")["{0}"]
    _, stages = store.read_run(h5)
    buckle = store.read_stage(h5, stages[1].key)
    F = buckle["frames/positions"].shape[0]
    assert F > 2
    ok, r = solve(app, "ReadHistory", HDF5=h5, Stage="buckle", Frame=1)
    assert ok and decode(r, "Frames")["{0}"] == [F]
    assert np.abs(xyz(decode(r, "Curves")["{0}"][0]) - buckle["frames/positions"][1]).max() <= 1e-12
    assert decode(r, "Reactions")["{0}"] == []  # recorded frames store no reactions
    ok, last = solve(app, "ReadHistory", HDF5=h5, Stage="1", Frame=-1)
    assert np.abs(xyz(decode(last, "Curves")["{0}"][0]) - buckle["final/positions"]).max() <= 1e-12
    assert "warnings" not in r
    ok, r = solve(app, "ReadHistory", modelunits="Millimeters", HDF5=h5, Stage="buckle", Frame=1)
    assert ok and r["warnings"] == ["the Rhino document's units are Millimeters; bendform reads and returns "
                                    "metres (nothing is scaled)"]
    ok, r = solve(app, "ReadHistory", HDF5=h5, Stage="bukle", Frame=0)
    assert not ok and "did you mean 'buckle'" in r["errors"][0]
    ok, r = solve(app, "ReadHistory", HDF5=h5, Stage="buckle", Frame=F + 1)
    assert not ok and f"give 0 to {F - 1}, or -1" in r["errors"][0]
    ok, r = solve(app, "ReadHistory", HDF5=h5 + ".missing", Stage="buckle", Frame=0)
    assert not ok and "no such file" in r["errors"][0]


# ------------------------------------------------------------------------------------------ FormFindStrips
ELASTICA = dict(Width=0.05, Thickness=0.004, E=5.0e9, G=0.5e9, Density=600.0, Strength=40.0e6, Segments=16,
                Normal=None, JoinA=[], JoinB=[], Increments=4, SelfWeight=False, Tolerance=0.001)


def test_form_find_strips_is_the_elastica_and_its_yaml_runs_the_same(app, cli_run, tmp_path):
    line = rhino3dm.NurbsCurve.Create(False, 1, [rhino3dm.Point3d(0, 0, 0), rhino3dm.Point3d(2, 0, 0)])
    P = rhino3dm.Point3d
    ok, reply = solve(app, "FormFindStrips", Curves=[line], Supports=[P(0, 0, 0)], MoveFrom=[P(2, 0, 0)],
                      MoveTo=[P(1.5, 0, 0)], Hint=rhino3dm.Vector3d(0, 0, 0.01), **ELASTICA)
    assert ok and "errors" not in reply, reply.get("errors")
    (curve,) = decode(reply, "Curves")["{0}"]
    x = xyz(curve)
    assert x.shape == (17, 3)
    assert x[8, 2] == pytest.approx(0.5848, abs=0.003)  # the pinned elastica's rise (closed form)
    assert x[-1] == pytest.approx([1.5, 0, 0], abs=1e-9)
    (mesh,) = decode(reply, "Ribbons")["{0}"]
    assert mesh.Faces.Count == 16
    yaml_text = "\n".join(decode(reply, "Scenario")["{0}"]) + "\n"
    (tmp_path / "strips.yaml").write_text(yaml_text)
    code, out, _ = cli_run(str(tmp_path / "strips.yaml"))
    assert code == 0
    assert np.abs(cli_final(out)["move-supports"]["final/positions"] - x).max() <= 1e-12
    reactions = decode(reply, "Reactions")["{0}"]
    assert sum(r["X"] for r in reactions) == pytest.approx(0.0, abs=1e-6)


def test_form_find_strips_input_errors(app):
    P = rhino3dm.Point3d
    line = rhino3dm.NurbsCurve.Create(False, 1, [P(0, 0, 0), P(2, 0, 0)])
    ok, reply = solve(app, "FormFindStrips", Curves=[line], Supports=[P(0, 0.5, 0)], MoveFrom=[], MoveTo=[],
                      Hint=None, **ELASTICA)
    assert not ok and reply["errors"][0].startswith("Supports item 0: the point [0.0, 0.5, 0.0] lies on no curve")
    ok, reply = solve(app, "FormFindStrips", Curves=[line], Supports=[P(0, 0, 0)], MoveFrom=[P(2, 0, 0)],
                      MoveTo=[], Hint=None, **ELASTICA)
    assert not ok and reply["errors"] == ["MoveFrom and MoveTo: give as many points in each (1 and 0)"]
    # no supports: the strip would fall; refused before solving, in run-scenario's words, with the YAML built
    ok, reply = solve(app, "FormFindStrips", Curves=[line], Supports=[], MoveFrom=[], MoveTo=[], Hint=None,
                      **{**ELASTICA, "SelfWeight": True})
    (err,) = reply["errors"]
    assert not ok and err.startswith("error: invalid scenario\nstrips.yaml:") and "is a mechanism" in err
    assert decode(reply, "Scenario")["{0}"][0].startswith("# Built by bendform-hops")


def test_crossing_strips_get_a_node_and_a_join_at_the_crossing():
    a = np.array([[0, 0, 0], [2, 0, 0]], float)
    b = np.array([[0.73, -1, 0], [0.73, 1, 0]], float)
    spec = Strips([a, b], 0.05, 0.004, 5e9, 0.5e9, 600, segments=4, supports=np.array([[0, 0, 0], [2, 0, 0]]),
                  join_a=np.array([[0.73, 0, 0]]), join_b=np.array([[0.73, 0, 0]]), self_weight=True)
    data, text = strips_scenario(spec)
    rods = data["geometry"]["rods"]
    assert [0.73, 0.0, 0.0] in rods[0]["points"] and [0.73, 0.0, 0.0] in rods[1]["points"]
    (stage0, stage1) = data["stages"]
    join = stage0["actions"][-1]
    i = rods[0]["points"].index([0.73, 0.0, 0.0])
    assert join["action"] == "join" and join["a"] == [f"strip_0.{i}"] and join["b"] == ["strip_1.2"]
    assert stage0["actions"][0] == {"action": "pin", "nodes": ["strip_0.0", f"strip_0.{len(rods[0]['points']) - 1}"],
                                    "twist": "fixed", "name": "supports"}
    assert stage1["name"] == "self-weight" and "metres" in text
    with pytest.raises(StripsError, match="the same strip only"):
        strips_scenario(Strips([a, b], 0.05, 0.004, 5e9, 0.5e9, 600, join_a=np.array([[0.2, 0, 0]]),
                               join_b=np.array([[0.4, 0, 0]])))


# ------------------------------------------------------------------------------------------ over HTTP
def test_the_server_answers_hops_over_http(tmp_path):
    from hops.cli import make_server

    server, _ = make_server("127.0.0.1", 0, tmp_path / "runs")
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        with urllib.request.urlopen(url + "/", timeout=10) as r:
            assert r.status == 200 and "json" in r.headers["Content-Type"]
            listing = json.loads(r.read())
            assert [c["Name"] for c in listing] == ["RunScenario", "FormFindStrips", "ReadHistory"]
        body = request("RunScenario", Scenario="no-such-scenario", Overrides=[]).encode()
        req = urllib.request.Request(url + "/solve", data=body, headers={"Content-Type": "application/json"})
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(req, timeout=30)
        assert e.value.code == 500
        assert "no bundled scenario of that name" in json.loads(e.value.read())["errors"][0]
        req = urllib.request.Request(url + "/solve", data=request("RunScenario", Scenario="elastica",
                                                                  Overrides=[]).encode())
        with urllib.request.urlopen(req, timeout=30) as r:
            assert r.status == 200 and len(json.loads(r.read())["values"]) == len(listing[0]["Outputs"])
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def test_the_command_refuses_a_port_in_use(capsys):
    import logging
    import socket

    from hops.cli import main

    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    try:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            s.listen(1)
            assert main(["--port", str(s.getsockname()[1])]) == 2
    finally:
        # the command configures the root logger, as a program's entry point does: its handler writes to
        # this test's captured stderr, which later tests' log records must not reach once it is closed
        root.handlers[:], root.level = handlers, level
    assert "error: cannot listen on 127.0.0.1:" in capsys.readouterr().err
