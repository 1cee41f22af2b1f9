"""undemon: unsupervised monocular metric depth and ego-motion (UnDEMoN).

Importing this package is cheap and never imports torch: the torch parts live in
``undemon.nets``, ``undemon.geometry``, ``undemon.losses``, ``undemon.data`` and
``undemon.train``; the torch-free runtime is ``undemon.runtime``.
"""

import os as _os

__version__ = "0.1.0"
__all__ = ["__version__"]

# pyproject.toml maps undemon.runtime, .export, .cli, .models and .bench to the top-level folders
# runtime/, export/, cli/, models/ and bench/. An install resolves them; but when this folder is
# imported straight from a source checkout (Python started in the repository root puts it first on
# sys.path, ahead of the installed package), those subpackages are found next to it, in the
# checkout's root. (Without this, a regular install run from the checkout's root finds no
# undemon.runtime; pkgutil.extend_path would take them from the installed copy instead, mixing two
# versions; only a src/ layout avoids the shadowing.)
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "pyproject.toml")) and \
        _os.path.isfile(_os.path.join(_root, "runtime", "__init__.py")):
    __path__.append(_root)  # a package's __path__
del _root
