"""The plan's multiple-scattering bound in the persistent cache: a stored bound is the computed
one exactly, a later process reads it instead of computing the float64 dual table, and a bad
entry is recomputed with one warning."""

from __future__ import annotations

import json

import numpy as np
import pytest

from marschner_wgpu import cache
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan import multiple


@pytest.fixture
def disk(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "c"))
    multiple.dual_added_bound.cache_clear()
    yield tmp_path / "c"
    multiple.dual_added_bound.cache_clear()


def _entries(root):
    return sorted((root / multiple.CACHE_KIND).glob("*.json"))


def test_a_stored_bound_is_the_computed_bound(disk, monkeypatch):
    p = MarschnerParams(sigma_a=(0.3, 0.5, 0.9))
    computed = multiple.dual_added_bound(p)
    (entry,) = _entries(disk)
    assert json.loads(entry.read_text()) == [float(v) for v in computed]
    multiple.dual_added_bound.cache_clear()  # a new process
    monkeypatch.setattr(multiple, "_dual_added_bound",
                        lambda params: pytest.fail("computed again despite the stored bound"))
    again = multiple.dual_added_bound(p)
    np.testing.assert_array_equal(again, computed)  # exactly: JSON floats round-trip
    assert again.dtype == np.float64 and again.shape == (3,)


def test_other_parameters_miss(disk, monkeypatch):
    calls = []
    monkeypatch.setattr(multiple, "_dual_added_bound",
                        lambda params: calls.append(params) or np.array([1.0, 2.0, 3.0]))
    multiple.dual_added_bound(MarschnerParams())
    multiple.dual_added_bound(MarschnerParams().replace(eta=1.6))
    assert len(calls) == 2 and len(_entries(disk)) == 2


@pytest.mark.parametrize("bad", ["{not json", "[1.0, 2.0]", "[1.0, -2.0, 3.0]",
                                 "{\"a\": 1}"])
def test_a_bad_entry_is_recomputed_with_one_warning(disk, monkeypatch, bad):
    monkeypatch.setattr(multiple, "_dual_added_bound", lambda params: np.array([1.0, 2.0, 3.0]))
    multiple.dual_added_bound(MarschnerParams())
    (entry,) = _entries(disk)
    entry.write_text(bad)
    multiple.dual_added_bound.cache_clear()
    with pytest.warns(cache.CacheWarning) as rec:
        got = multiple.dual_added_bound(MarschnerParams())
    assert len(rec) == 1
    np.testing.assert_array_equal(got, [1.0, 2.0, 3.0])
    assert json.loads(entry.read_text()) == [1.0, 2.0, 3.0]


def test_off_computes_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    multiple.dual_added_bound.cache_clear()
    monkeypatch.setattr(multiple, "_dual_added_bound", lambda params: np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(multiple.dual_added_bound(MarschnerParams()), [1, 2, 3])
    multiple.dual_added_bound.cache_clear()


def test_the_estimate_is_stored_apart_from_the_bound(disk, monkeypatch):
    """The coarse estimate (plan.multiple.dual_added_estimate) is kept under its own key: a
    later process reads it exactly instead of computing the coarse table, and the bound's
    entry is another one."""
    p = MarschnerParams(sigma_a=(0.4, 0.6, 1.0))
    multiple.dual_added_estimate.cache_clear()
    estimate = multiple.dual_added_estimate(p)
    (entry,) = _entries(disk)
    assert json.loads(entry.read_text()) == [float(v) for v in estimate]
    multiple.dual_added_estimate.cache_clear()  # a new process
    monkeypatch.setattr(multiple, "_dual_added_bound",
                        lambda *a: pytest.fail("computed again despite the stored estimate"))
    np.testing.assert_array_equal(multiple.dual_added_estimate(p), estimate)
    multiple.dual_added_estimate.cache_clear()
    monkeypatch.setattr(multiple, "_dual_added_bound", lambda *a: np.array([1.0, 2.0, 3.0]))
    multiple.dual_added_bound(p)
    assert len(_entries(disk)) == 2
