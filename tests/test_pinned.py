"""Every result the README and docs state, pinned: recomputed and compared with tests/pinned.json
(regenerate with `python benchmarks/pinned.py --write` after an intended change), and the document
must still print it."""

import json

import numpy as np
import pytest

from conftest import ROOT

PINNED = json.loads((ROOT / "tests/pinned.json").read_text())


@pytest.fixture(scope="module", params=sorted(PINNED))
def group(request):
    import pinned
    return request.param, pinned.to_json(pinned.compute(request.param))


def test_pinned_values(group):
    name, got = group
    want = PINNED[name]
    assert set(got) == set(want), f"{name}: figures added or lost: {set(got) ^ set(want)}"
    for k, e in want.items():
        g = got[k]["value"]
        if e["tol"] is None:
            assert g == e["value"], (name, k, g, e["value"])
        elif e["tol"] == 0:
            assert g == pytest.approx(e["value"], abs=1e-12), (name, k)
        else:
            assert np.isfinite(g) == np.isfinite(e["value"]), (name, k)
            if np.isfinite(g):
                assert g == pytest.approx(e["value"], rel=e["tol"], abs=1e-15), (name, k, g, e["value"])


def test_documents_print_the_pinned_figures():
    missing = []
    for name, vals in PINNED.items():
        for k, e in vals.items():
            if e["text"] and e["text"] not in (ROOT / e["doc"]).read_text():
                missing.append((name, k, e["doc"], e["text"]))
    assert not missing, missing
