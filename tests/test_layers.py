"""The layers of ``pipeline/`` import one way (docs/architecture.md): a module imports only the
layers listed for its own, never one above it; ``muscles`` never imports ``pipeline``."""

import ast
from pathlib import Path

import pytest

from tests.conftest import REPO

ALLOWED = {
    "errors": set(),
    "progress": set(),
    "blas_threads": {"errors"},
    "multibody": {"errors", "progress", "blas_threads"},
    "musculoskeletal": {"errors", "progress", "blas_threads", "multibody"},
    "optimization": {"errors", "progress", "blas_threads"},
    "analyses": {"errors", "progress", "blas_threads", "multibody", "musculoskeletal", "optimization"},
    "io": {"errors", "progress", "multibody", "musculoskeletal"},
    "studies": {"errors", "progress", "blas_threads", "multibody", "musculoskeletal", "optimization", "analyses",
                "io"},
    "sweeps": {"errors", "progress", "blas_threads", "multibody", "musculoskeletal", "optimization", "analyses",
               "io", "studies"},
    "viewer": {"errors", "progress", "multibody", "io"},
    "inspection": {"errors", "progress", "blas_threads", "multibody", "musculoskeletal", "io", "studies", "viewer"},
    "notebook": {"errors", "progress", "blas_threads", "multibody", "musculoskeletal", "optimization", "analyses",
                 "io", "studies", "sweeps", "viewer", "inspection"},
    "cli": {"errors", "progress", "io", "studies", "sweeps", "viewer", "inspection"},
    "__main__": {"cli"},
    "__init__": set(),
}
"""Layer (first name under ``pipeline``) → the layers it may import besides itself."""


def layer_of(module: str) -> str | None:
    """The layer of a module name; ``pipeline`` itself (its ``__version__``) is ``__init__``."""
    if module in ("pipeline", "pipeline.__version__"):
        return "__init__"
    parts = module.split(".")
    return parts[1] if parts[0] == "pipeline" and len(parts) > 1 else None


def imported_modules(path: Path) -> set[str]:
    """Absolute module names imported by a file (``from pipeline import x`` counts as ``pipeline.x``)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "pipeline":
                names.update(f"pipeline.{alias.name}" for alias in node.names)
            else:
                names.add(node.module)
    return names


def module_name(path: Path) -> str:
    rel = path.relative_to(REPO).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__" and len(parts) > 2:
        parts = parts[:-1]
    return ".".join(parts)


PIPELINE_FILES = sorted((REPO / "pipeline").rglob("*.py"))


@pytest.mark.parametrize("path", PIPELINE_FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_a_pipeline_module_imports_only_the_layers_below_it(path):
    own = layer_of(module_name(path))
    assert own in ALLOWED, f"{path}: layer '{own}' is not in the layer map (tests/test_layers.py, docs/architecture.md)"
    upward = sorted(m for m in imported_modules(path)
                    if layer_of(m) not in (None, own, "__init__") and layer_of(m) not in ALLOWED[own])
    assert not upward, f"{path.relative_to(REPO)} ({own}) imports {upward}"


@pytest.mark.parametrize("path", sorted((REPO / "muscles").rglob("*.py")), ids=lambda p: p.name)
def test_the_muscle_physics_never_imports_pipeline(path):
    assert not [m for m in imported_modules(path) if m.split(".")[0] == "pipeline"]
