"""The documentation cites only what the project has."""

import re

from conftest import ROOT

FILES = [p for pat in ("src/**/*.py", "docs/*.md", "README.md", "problems/*.toml", "scenarios/**/*.toml",
                       "benchmarks/*.py", "tests/*.py") for p in ROOT.glob(pat)]


def test_every_cited_method_section_exists():
    sections = set(re.findall(r"^## (\d+)\.", (ROOT / "docs/method.md").read_text(), flags=re.M))
    cited = {}
    for f in FILES:
        for n in re.findall(r"method\.md §(\d+)", f.read_text()):
            cited.setdefault(n, []).append(f.name)
    assert cited, "no citation found: the check would pass vacuously"
    missing = {n: fs for n, fs in cited.items() if n not in sections}
    assert not missing, f"cited sections missing from docs/method.md: {missing}"


def test_docs_cite_no_file_outside_the_project():
    bad = []
    for f in FILES:
        if f.name == "test_docs.py":
            continue
        for m in re.findall(r"\.\./shared\S*", f.read_text()):
            bad.append((f.name, m))
    assert not bad, bad


def test_documented_paths_exist():
    """Every `docs/…`, `scenarios/…`, `problems/…`, `benchmarks/…` path named in the docs exists."""
    bad = []
    for f in [ROOT / "README.md", *ROOT.glob("docs/*.md")]:
        for m in re.findall(r"`((?:docs|scenarios|problems|benchmarks)/[\w./-]+\.\w+)`", f.read_text()):
            if not (ROOT / m).exists():
                bad.append((f.name, m))
    assert not bad, bad
