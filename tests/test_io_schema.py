"""The validation mechanism and the unit table, against hand-written expectations (closed form)."""

import math

import numpy as np
import pytest

from stiffpose.errors import InputError
from stiffpose.io import schema
from stiffpose.io.csvfile import read_table
from stiffpose.io.units import factor, lookup, to_si


@pytest.mark.parametrize("unit, f, dim", [
    ("m", 1.0, "length"), ("mm", 1e-3, "length"), ("cm", 1e-2, "length"), ("um", 1e-6, "length"),
    ("µm", 1e-6, "length"), ("nm", 1e-9, "length"), ("rad", 1.0, "angle"), ("deg", math.pi / 180, "angle"),
    ("mrad", 1e-3, "angle"), ("urad", 1e-6, "angle"), ("N", 1.0, "force"), ("kN", 1e3, "force"),
    ("N*m", 1.0, "torque"), ("N·m", 1.0, "torque"), ("N.m", 1.0, "torque"), ("Nm", 1.0, "torque"),
    ("kN*m", 1e3, "torque"), ("kN.m", 1e3, "torque"), ("N*m/rad", 1.0, "stiffness"),
    ("MN*m/rad", 1e6, "stiffness"), ("MN.m/rad", 1e6, "stiffness"), ("MNm/rad", 1e6, "stiffness"),
    ("kN·m/rad", 1e3, "stiffness"), ("N*m/deg", 180 / math.pi, "stiffness"), ("deg/s", math.pi / 180, "angular velocity"),
    # lower-case newton aliases, and surrounding blanks
    ("kn", 1e3, "force"), ("n*m/rad", 1.0, "stiffness"), ("kn.m/rad", 1e3, "stiffness"), (" mm ", 1e-3, "length"),
])
def test_unit_table(unit, f, dim):
    got, d = lookup(unit)
    assert d == dim and got == pytest.approx(f, rel=1e-15)
    assert factor(unit, "u", dim) == pytest.approx(f, rel=1e-15)


def test_units_refuse_what_they_do_not_know():
    for bad, msg in ((5, "expected a unit name"), ("furlong", "unknown unit 'furlong'"), ("NM", "ambiguous or mis-cased"),
                     ("Mm", "did you mean mm"), ("DEG", "did you mean deg"), ("mn*m/rad", "MN\\*m/rad"),
                     ("MM", "did you mean mm")):
        with pytest.raises(InputError, match=msg):
            lookup(bad, "f")
    with pytest.raises(InputError, match="f: 'deg' is an angle unit, expected a length unit"):
        factor("deg", "f", "length")


def test_to_si_scalars_and_arrays():
    assert to_si(250.0, "mm", dimension="length") == pytest.approx(0.25)
    a = to_si([1.0, 2.0], "kN", dimension="force")
    assert isinstance(a, np.ndarray) and a.tolist() == [1000.0, 2000.0]
    with pytest.raises(InputError, match="expected a force unit"):
        to_si(1.0, "m", dimension="force")


def test_number_bounds_and_messages():
    d = {"a": 2, "b": -1.0, "c": True, "e": float("nan"), "f": 1e13, "s": "x"}
    assert schema.number(d, "a", "p.toml") == 2.0 and isinstance(schema.number(d, "a", "p.toml"), float)
    assert schema.number(d, "zz", "p.toml", 7.5) == 7.5
    cases = [(dict(key="zz"), "p.toml: missing key 'zz' (a number)"), (dict(key="c"), "p.toml: c: expected a number"),
             (dict(key="s"), "expected a number, got 'x'"), (dict(key="e"), "expected a finite number"),
             (dict(key="f"), "magnitude ≤ 1e+12"), (dict(key="b", positive=True), "expected a positive number"),
             (dict(key="b", nonneg=True), "expected a number ≥ 0"), (dict(key="a", lo=3.0), "in [3.0, inf]"),
             (dict(key="a", hi=1.0), "in [-inf, 1.0]")]
    for kw, msg in cases:
        key = kw.pop("key")
        with pytest.raises(InputError) as e:
            schema.number(d, key, "p.toml", **kw)
        assert msg in str(e.value)
    assert schema.number({"a": 0.0}, "a", "p.toml", nonneg=True) == 0.0
    assert schema.number({"a": 3.0}, "a", "p.toml", lo=3.0, hi=3.0) == 3.0
    assert schema.number({"a": 2}, "a", "p.toml: sec") == 2.0
    with pytest.raises(InputError, match="p.toml: sec.a: expected a positive"):
        schema.number({"a": 0}, "a", "p.toml: sec", positive=True)


def test_integer_string_numbers_fields():
    assert schema.integer({"n": 4}, "n", "p", lo=4, hi=4) == 4
    for d, kw, msg in (({"n": 4.0}, {}, "expected an integer"), ({"n": True}, {}, "expected an integer"),
                       ({"n": 3}, dict(lo=4), "in [4, inf]"), ({"n": 5}, dict(hi=4), "in [-inf, 4]"),
                       ({}, {}, "missing key 'n' (an integer)")):
        with pytest.raises(InputError, match=msg.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
            schema.integer(d, "n", "p", **kw)
    assert schema.integer({}, "n", "p", 9) == 9
    assert schema.string({"k": "norm"}, "k", "p", choices=("norm", "lateral")) == "norm"
    with pytest.raises(InputError, match="expected a string"):
        schema.string({"k": 1}, "k", "p")
    with pytest.raises(InputError, match=r"missing key 'k' \(norm \| lateral\)"):
        schema.string({}, "k", "p", choices=("norm", "lateral"))
    np.testing.assert_array_equal(schema.numbers({"v": [1, 2]}, "v", "p", 2), [1.0, 2.0])
    np.testing.assert_array_equal(schema.numbers({}, "v", "p", 2, [0, 0]), [0.0, 0.0])
    for v, msg in (([1, 2, 3], "expected 2 numbers, got 3"), ([1, "a"], "expected a list of numbers"),
                   ([1, float("inf")], "expected finite numbers"), ("12", "expected a list of numbers")):
        with pytest.raises(InputError, match=msg):
            schema.numbers({"v": v}, "v", "p", 2)
    with pytest.raises(InputError, match="missing keys 'a', 'b'"):
        schema.fields({}, "p", ("a", "b"))
    with pytest.raises(InputError, match="expected a table, got 3"):
        schema.fields(3, "p")
    assert schema.suggest("objectve", ("objective", "tilt_deg")) == " (did you mean 'objective'?)"
    assert schema.suggest("zzzz", ("objective",)) == ""
    assert schema.tables({}, "holes", "p") == [] and schema.table({}, "x", "p") == {}
    with pytest.raises(InputError, match=r"missing table \[x\]"):
        schema.table({}, "x", "p", required=True)
    with pytest.raises(InputError, match=r"holes: expected an array of tables"):
        schema.tables({"holes": [1]}, "holes", "p")
    assert schema.unit({}, "length_unit", "p", "length", "mm") == 1e-3
    assert schema.unit({"length_unit": "cm"}, "length_unit", "p", "length", "m") == 1e-2


def test_csv_table_units_and_text_columns(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("# comment\nname,x[cm],y\n a ,5,6\n")
    path, cols, scale, body = read_table(p, {"name": None, "x": "length", "y": "length"}, required=("x",))
    assert cols == ["name", "x", "y"] and scale == [1.0, 1e-2, 1.0] and body == [(3, [" a ", "5", "6"])]
    p.write_text("name[mm],x\na,1\n")
    with pytest.raises(InputError, match="column 'name\\[mm\\]': this column takes no unit"):
        read_table(p, {"name": None, "x": "length"})
    p.write_text("x,y\n1\n")
    with pytest.raises(InputError, match="row 2: expected 2 values, got 1"):
        read_table(p, {"x": "length", "y": "length"})
    p.write_text("y\n1\n")
    with pytest.raises(InputError, match="missing column 'x'"):
        read_table(p, {"x": "length", "y": "length"}, required=("x",))
