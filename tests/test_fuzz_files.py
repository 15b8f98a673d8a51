"""A fuzzing run kept as a test: malformed variants of every file kind (problems of each kind, cells,
robot files, URDFs, hole and measurement CSVs) load or fail with an InputError that names the file —
never another exception, never a hang."""

import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import stiffpose as sp
from conftest import ROOT

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

VALUES = st.one_of(
    st.integers(-10 ** 15, 10 ** 15), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
    st.text(max_size=12), st.lists(st.floats(-1e300, 1e300), max_size=8), st.just({}), st.just([]),
    st.lists(st.lists(st.integers(-3, 3), max_size=3), max_size=3), st.just("nope.toml"), st.just(10 ** 12))


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').encode("unicode_escape").decode().replace(
            "\\\\\\\\", "\\\\") + '"' if v.isprintable() else '"x"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f'"{k}" = {_toml_value(x)}' for k, x in v.items()) + " }"
    raise TypeError(v)


def dumps(doc: dict) -> str:
    """A TOML writer for the fuzzer (inline tables; enough for every value a loader reads)."""
    return "\n".join(f'"{k}" = {_toml_value(v)}' for k, v in doc.items()) + "\n"


def _paths(d, pre=()):
    out = [pre] if pre else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, pre + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d[:3]):
            out += _paths(v, pre + (i,))
    return out


def _mutate(doc, path, how, value):
    import copy
    doc = copy.deepcopy(doc)
    *head, last = path
    node = doc
    for k in head:
        node = node[k]
    if how == "delete":
        del node[last]
    elif how == "replace":
        node[last] = value
    else:                                     # a typo'd sibling key
        if isinstance(node, dict):
            node[str(last) + "x"] = value
    return doc


def _absolute(doc: dict, base):
    """Relative paths of the bundled files made absolute so the variant can live in tmp_path."""
    for k in ("scenario", "holes_csv", "robot"):
        v = doc.get(k)
        if isinstance(v, str) and v.endswith((".toml", ".csv")):
            doc[k] = str((base / v).resolve())
    return doc


FILES = {
    "posture": ROOT / "problems/drill_posture.toml",
    "placement": ROOT / "problems/worktable_placement.toml",
    "kinematics": ROOT / "problems/ik_demo.toml",
    "identification": ROOT / "problems/identification_thesis.toml",
    "zone": ROOT / "problems/zone_thesis_points.toml",
    "workspace": ROOT / "problems/workspace.toml",
    "job": ROOT / "problems/drill_job.toml",
    "cell": ROOT / "scenarios/cells/m10ia_drilling_cell.toml",
    "robot": ROOT / "scenarios/robots/fanuc_m10ia/robot.toml",
}


def _load(kind, p):
    if kind == "cell":
        return sp.load_scenario(p)
    if kind == "robot":
        return sp.load_robot(p)
    return sp.load_problem(p)


def _check(kind, p):
    try:
        _load(kind, p)
    except sp.InputError as exc:
        assert str(p) in str(exc) or p.name in str(exc), f"message does not name the file: {exc}"


@pytest.mark.parametrize("kind", sorted(FILES))
def test_fuzzed_toml_files(tmp_path, kind):
    src = FILES[kind]
    doc = tomllib.loads(src.read_text())
    if kind == "robot":
        for m in doc.get("meshes", []):
            m["file"] = str(src.parent / m["file"])
    doc = _absolute(doc, src.parent)
    paths = _paths(doc)

    @SETTINGS
    @given(st.sampled_from(paths), st.sampled_from(["delete", "replace", "typo"]), VALUES)
    def one(path, how, value):
        p = tmp_path / f"{kind}.toml"
        p.write_text(dumps(_mutate(doc, path, how, value)))
        _check(kind, p)

    one()


@SETTINGS
@given(st.binary(max_size=400))
def test_garbage_bytes_are_refused_cleanly(tmp_path, data):
    for name, loader in (("g.toml", sp.load_problem), ("g.urdf", sp.load_robot), ("g.csv", sp.read_holes),
                         ("m.csv", sp.read_measurements)):
        p = tmp_path / name
        p.write_bytes(data)
        try:
            loader(p)
        except sp.InputError as exc:
            assert str(p) in str(exc)


CSV_CELLS = st.one_of(st.just(""), st.just("nan"), st.just("1e400"), st.just("abc"), st.just("0.5"),
                      st.just("-1"), st.just("1e300"), st.text(max_size=6))


@SETTINGS
@given(st.lists(st.sampled_from(["name", "x", "y", "z", "nx", "ny", "nz", "thrust", "torque", "x[mm]",
                                 "thrust[kN]", "z[deg]", "thurst", "q1"]), min_size=1, max_size=9),
       st.lists(st.lists(CSV_CELLS, min_size=1, max_size=9), max_size=3))
def test_fuzzed_hole_csv(tmp_path, head, rows):
    import csv
    import io
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for r in rows:
        w.writerow(r)
    p = tmp_path / "h.csv"
    p.write_text(buf.getvalue())
    try:
        sp.read_holes(p, {"thrust": 250.0})
    except sp.InputError as exc:
        assert str(p) in str(exc)


def test_fifo_and_symlink_loop_are_refused(tmp_path):
    import os
    f = tmp_path / "fifo.toml"
    os.mkfifo(f)
    with pytest.raises(sp.InputError, match="not a regular file"):
        sp.load_problem(f)
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(sp.InputError, match="cannot read"):
        sp.load_problem(a)
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    with pytest.raises(sp.InputError):
        sp.load_problem(deep)


URDF = ROOT / "scenarios/robots/fanuc_m10ia/m10ia.urdf"


@SETTINGS
@given(st.data())
def test_fuzzed_urdf_attributes(tmp_path, data):
    import re
    text = URDF.read_text().replace('filename="meshes/', f'filename="{URDF.parent}/meshes/')
    spans = [m.span(1) for m in re.finditer(r'="([^"]*)"', text)]
    a, b = data.draw(st.sampled_from(spans))
    new = data.draw(st.sampled_from(["", "nan", "0 0 0", "1e400 0 0", "x", "link_9", "base_link", "-1", "prismatic",
                                     "continuous", "package://nowhere/m.stl", "1 2"]))
    p = tmp_path / "r.urdf"
    p.write_text(text[:a] + new + text[b:])
    try:
        sp.load_robot(p)
    except sp.InputError as exc:
        assert str(p) in str(exc)
