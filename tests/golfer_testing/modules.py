"""Loading a repository script (``scripts/``, ``bench/``) as a module, to test its functions."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

REPO_ROOT = Path(__file__).resolve().parents[2]


def load_script(relative_path: str, name: str) -> ModuleType:
    """The file at ``relative_path`` from the repository root, imported as module ``name``
    (registered in ``sys.modules``: dataclasses look their module up there), with its folder
    on ``sys.path`` as when Python runs it (the scripts import their siblings)."""
    folder = str((REPO_ROOT / relative_path).parent)
    if folder not in sys.path:
        sys.path.append(folder)
    spec = importlib.util.spec_from_file_location(name, REPO_ROOT / relative_path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
