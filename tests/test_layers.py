"""The package's layers: no module imports a package of its own layer or above."""

import importlib.util
from pathlib import Path

from helpers import ROOT

_spec = importlib.util.spec_from_file_location("import_layers", ROOT / "scripts/import_layers.py")
layers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(layers)


def test_no_package_imports_one_above_it():
    edges = layers.graph()
    assert layers.violations(edges) == []
    packages = {p.name for p in layers.PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"}
    modules = {p.stem for p in layers.PACKAGE.glob("*.py")} - {"__init__"}
    assert packages | modules == set(layers.LEVEL)  # every part has its layer


def test_upward_sideways_and_lazy_imports_are_found(tmp_path: Path):
    package = tmp_path / "focus"
    for name in ("files", "masks", "offline", "recordings"):
        (package / name).mkdir(parents=True)
    (package / "files" / "a.py").write_text("def f():\n    from focus.offline import train\n")
    (package / "recordings" / "b.py").write_text("import focus.data.replay\n")
    (package / "masks" / "c.py").write_text("from focus import errors\nfrom focus.files import a\n")
    (package / "offline" / "d.py").write_text("from focus.masks.c import x\n")
    assert layers.violations(layers.graph(package)) == [
        "files -> offline: files/a.py",
        "recordings -> data: recordings/b.py",
    ]
