"""Pure physics of the rotor-TPJB model (no ROS import here). Paper Eqs 1-24, Appendix."""
from pathlib import Path as _Path

from .kernels import cache_dependencies as _cache_dependencies
from .nbcache import invalidate_stale as _invalidate

_HERE = _Path(__file__).parent
# numba caches a function keyed on its own file only; each kernel compiles the ones it calls (and the constants it
# imports) into itself, so its cache is dropped when any of those sources change (list derived from its imports)
for _mod, _deps in _cache_dependencies().items():
    _invalidate(str(_HERE / f"{_mod}.py"), [str(_HERE / f"{d}.py") for d in _deps])
