"""The kernel cache is keyed on every kernel source, so an edit can never load stale code."""

from __future__ import annotations

import pathlib

import numba

from controllers import compiled


def _tree(root: pathlib.Path, callee: str) -> None:
    (root / "controllers").mkdir(parents=True, exist_ok=True)
    (root / "telecoop_envs").mkdir(parents=True, exist_ok=True)
    (root / "controllers" / "law.py").write_text(f"from controllers.compiled import kernel\n\n@kernel\ndef f(x):\n    return {callee}\n")
    (root / "telecoop_envs" / "caller.py").write_text("from controllers.law import f\n\n@kernel\ndef g(x):\n    return f(x)\n")
    (root / "telecoop_envs" / "notes.py").write_text("NOTES = 'no kernels here'\n")


def test_editing_a_callee_module_changes_the_cache_folder(tmp_path: pathlib.Path) -> None:
    _tree(tmp_path, "x + 1.0")
    before = compiled.kernel_sources_digest(tmp_path)
    _tree(tmp_path, "x + 2.0")  # the callee's module changes, the caller's does not
    assert compiled.kernel_sources_digest(tmp_path) != before


def test_files_without_kernels_do_not_move_the_cache(tmp_path: pathlib.Path) -> None:
    _tree(tmp_path, "x + 1.0")
    before = compiled.kernel_sources_digest(tmp_path)
    (tmp_path / "telecoop_envs" / "notes.py").write_text("NOTES = 'edited'\n")
    assert compiled.kernel_sources_digest(tmp_path) == before


def test_numba_caches_into_the_folder_of_the_current_sources(monkeypatch) -> None:
    configured = numba.config.CACHE_DIR  # type: ignore[attr-defined]  # numba.config is filled at run time
    assert str(compiled.cache_directory()) == configured
    monkeypatch.setenv(compiled.CACHE_ENVIRONMENT_VARIABLE, "/somewhere/else")
    assert compiled.cache_directory() == pathlib.Path("/somewhere/else") / compiled.kernel_sources_digest()
