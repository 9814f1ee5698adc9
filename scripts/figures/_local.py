"""Make ``warpcell`` and ``warpcell.kernels`` resolve to this checkout.

The editable install maps ``warpcell.kernels`` to the top-level ``kernels/`` of whatever
checkout was installed, even when ``PYTHONPATH=.`` puts this checkout's ``warpcell`` first; a
mix of this ``warpcell/stepper.py`` with another checkout's kernels fails at the first launch.
Importing this module (before ``warpcell``) installs a finder that serves ``warpcell.kernels``
from this checkout's ``kernels/``.
"""

import importlib.abc
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
KERNELS = ROOT / "kernels"


class _LocalKernels(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name != "warpcell.kernels" and not name.startswith("warpcell.kernels."):
            return None
        sub = name.split(".")[2:]
        if not sub:
            return importlib.util.spec_from_file_location(name, KERNELS / "__init__.py",
                                                          submodule_search_locations=[str(KERNELS)])
        file = KERNELS.joinpath(*sub[:-1], sub[-1] + ".py")
        if file.exists():
            return importlib.util.spec_from_file_location(name, file)
        pkg = KERNELS.joinpath(*sub)
        if (pkg / "__init__.py").exists():
            return importlib.util.spec_from_file_location(name, pkg / "__init__.py",
                                                          submodule_search_locations=[str(pkg)])
        return None


def install():
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    if not any(isinstance(f, _LocalKernels) for f in sys.meta_path):
        sys.meta_path.insert(0, _LocalKernels())
    loaded = sys.modules.get("warpcell.kernels")
    if loaded is not None and Path(loaded.__file__).resolve().parent != KERNELS:
        raise ImportError(f"warpcell.kernels was already imported from {loaded.__file__}, not {KERNELS}; "
                          "import scripts/figures/common.py before warpcell")
    w = sys.modules.get("warpcell")
    if w is not None and Path(w.__file__).resolve().parent != ROOT / "warpcell":
        raise ImportError(f"warpcell was already imported from {w.__file__}, not {ROOT / 'warpcell'}")


install()
