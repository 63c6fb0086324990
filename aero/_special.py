"""The Bessel and Hankel functions of the flat-plate aerodynamics (Theodorsen's and Sears's functions), from
scipy.special, loaded at their first evaluation instead of at import.

Importing scipy.special takes about 0.3 s, and every command that loads a case imports aero (to build its deck), most
without evaluating a Bessel function: the standard library's lazy loader defers that cost to the first call.
"""
import importlib.util
import sys


def _lazy(name: str):
    """The module ``name``, executed at the first access of one of its attributes (``importlib.util.LazyLoader``)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


special = _lazy("scipy.special")


def hankel2(order, x):
    """Hankel function of the second kind ``H2_order(x) = J_order(x) - i Y_order(x)`` (scipy.special.hankel2)."""
    return special.hankel2(order, x)


def j0(x):
    """Bessel function of the first kind of order 0 (scipy.special.j0)."""
    return special.j0(x)


def j1(x):
    """Bessel function of the first kind of order 1 (scipy.special.j1)."""
    return special.j1(x)
