"""Every export has a numpydoc docstring with the sections docs/api-conventions.md asks for.

An export is a class or a function in ``condperc.__all__`` or in the
``__all__`` of a public module.  A function needs Parameters (when it takes
any), Returns (or Yields), Raises, See Also and Examples; a class needs
Attributes (or Parameters), See Also and Examples; an exception or a warning
class needs See Also and Examples.  The Examples are doctests, run by
pytest's ``--doctest-modules`` on ``condperc/``.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import pytest

numpydoc = pytest.importorskip("numpydoc.docscrape", reason="numpydoc is in the docs extra")

#: The public modules whose ``__all__`` is the API (docs/api.rst lists them too).
PUBLIC = ("condperc", "condperc.mechanics", "condperc.percolation", "condperc.circuit",
          "condperc.scaling", "condperc.experiment", "condperc.labdata", "condperc.plotting",
          "condperc.physics", "condperc.conduction", "condperc.units", "condperc.audit",
          "condperc.study", "condperc.validation")

def _exports():
    """(public name, object) of every exported class and function, each object once."""
    seen = {}
    for module_name in PUBLIC:
        module = importlib.import_module(module_name)
        for name in module.__all__:
            obj = getattr(module, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            seen.setdefault((obj.__module__, obj.__qualname__), (f"{module_name}.{name}", obj))
    return sorted(seen.values(), key=lambda item: item[0])


EXPORTS = _exports()


def _required(obj) -> list[str]:
    if inspect.isclass(obj):
        if issubclass(obj, (BaseException, Warning)):
            return ["See Also", "Examples"]
        return ["Attributes|Parameters", "See Also", "Examples"]
    takes = list(inspect.signature(obj).parameters)
    return ["Parameters"] * bool(takes) + ["Returns|Yields", "Raises", "See Also", "Examples"]


def _missing(obj) -> list[str]:
    if inspect.isclass(obj):
        doc = numpydoc.ClassDoc(obj, config={"show_class_members": False})
    else:
        doc = numpydoc.FunctionDoc(obj)
    return [need for need in _required(obj)
            if not any(doc[section] for section in need.split("|"))]




def test_the_exports_are_found():
    names = {name for name, _ in EXPORTS}
    assert {"condperc.Params", "condperc.cluster_stats",
            "condperc.run_experiment", "condperc.labdata.fit"} <= names
    assert len(EXPORTS) > 100


@pytest.mark.parametrize("obj", [pytest.param(obj, id=name) for name, obj in EXPORTS])
def test_export_has_the_numpydoc_sections(obj):
    assert _missing(obj) == []


def test_the_checker_sees_a_missing_section():
    def documented(x):
        """One line.

        Parameters
        ----------
        x : int
            A number.

        Returns
        -------
        int
            The number.
        """
        return x

    assert _missing(documented) == ["Raises", "See Also", "Examples"]


def test_the_api_reference_lists_every_export():
    # docs/api.rst is written by hand; an export it leaves out has no page
    text = (Path(__file__).resolve().parent.parent / "docs" / "api.rst").read_text()
    listed = {line.strip() for line in text.splitlines() if line.startswith("   ")}
    on_top = {"EtchRun", "load_run", "simulate_etch", "ExperimentResult", "run_experiment",
              "ClusterStats", "cluster_stats"}  # documented under their subpackage
    absent = sorted(name for name, _ in EXPORTS
                    if name.rsplit(".", 1)[1] not in listed
                    and not (name.count(".") == 1 and name.rsplit(".", 1)[1] in on_top))
    assert absent == []
