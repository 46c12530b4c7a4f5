"""The kernels' caches are dropped when any compiled module's source changes."""

from __future__ import annotations

from touchdown import numba_cache


def test_refresh_drops_every_cache_when_a_compiled_source_changes(tmp_path, monkeypatch):
    for name in numba_cache.COMPILED:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"# {name}\n")
        (path.parent / "__pycache__").mkdir(exist_ok=True)
        (path.parent / "__pycache__" / f"{path.stem}.f-1.py311.nbi").write_text("index")
        (path.parent / "__pycache__" / f"{path.stem}.f-1.py311.1.nbc").write_text("code")
    monkeypatch.setattr(numba_cache, "_ROOT", tmp_path)
    monkeypatch.setattr(numba_cache, "_STAMP", tmp_path / "__pycache__" / "stamp")
    cached = lambda: sorted(p.name for p in tmp_path.rglob("*.nb[ic]"))  # noqa: E731
    assert numba_cache.refresh()  # no stamp yet: caches of unknown provenance go
    assert cached() == []
    (tmp_path / "mcts" / "__pycache__" / "search.g-1.py311.nbi").write_text("index")
    assert not numba_cache.refresh()  # sources unchanged: the new cache stays
    assert cached() == ["search.g-1.py311.nbi"]
    (tmp_path / "kernels.py").write_text("# kernels.py, edited\n")
    assert numba_cache.refresh()  # a helper module changed: its dependents' caches go too
    assert cached() == []
