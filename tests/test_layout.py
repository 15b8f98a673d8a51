"""The house rules of the layout: no private name crosses a module boundary, each file stays small,
the layer contract lists every package (docs/architecture.md)."""

import ast
import tomllib
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src" / "stiffpose"
ROOT = SRC.parent.parent
#: files allowed above ~300 lines (none today; an entry needs its reason and may only shrink)
LARGE: dict = {}


def _private_crossings(path: Path):
    tree = ast.parse(path.read_text())
    mods = {}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("stiffpose"):
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"from {node.module} import {a.name}")
                mods[a.asname or a.name] = node.module
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("stiffpose"):
                    mods[(a.asname or a.name).split(".")[0]] = a.name
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in mods \
                and node.attr.startswith("_") and not node.attr.startswith("__"):
            found.append(f"{node.value.id}.{node.attr}")
    return found


def test_no_private_name_crosses_a_module():
    bad = {str(p.relative_to(SRC)): f for p in SRC.rglob("*.py") if (f := _private_crossings(p))}
    assert not bad, bad


def test_the_private_name_check_can_fail(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("from stiffpose.kinematics.chain import _lincomb\nfrom stiffpose import kinematics as kin\n"
                 "kin._x(1)\n")
    assert _private_crossings(p) == ["from stiffpose.kinematics.chain import _lincomb", "kin._x"]


def test_files_stay_small():
    sizes = {str(p.relative_to(SRC)): len(p.read_text().splitlines()) for p in SRC.rglob("*.py")}
    big = {k: v for k, v in sizes.items() if v > LARGE.get(k, 320)}
    assert not big, f"split these (one job per file, ~300 lines): {big}"


def test_layer_contract_covers_every_package():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"][0]
    listed = {m.strip() for layer in cfg["layers"] for m in layer.split("|")}
    top = {f"stiffpose.{p.stem if p.is_file() else p.name}" for p in SRC.iterdir()
           if (p.suffix == ".py" and p.name != "__init__.py") or (p.is_dir() and (p / "__init__.py").exists())}
    assert top == listed, (top - listed, listed - top)
