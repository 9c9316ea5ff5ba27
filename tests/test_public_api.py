"""The public API is documented and unambiguous: numpydoc sections, every argument named, an example each."""

import importlib
import inspect
import pkgutil
import sys

import pytest

import pendulum

#: The public subpackages of the runtime (private modules re-exported, SciPy's convention).
SUBPACKAGES = (
    "pendulum.model",
    "pendulum.simulation",
    "pendulum.stability",
    "pendulum.optimal",
    "pendulum.paper",
    "pendulum.studies",
    "pendulum.envs",
)
MODULES = ("pendulum", *SUBPACKAGES, "pendulum.errors")


def _public_callables():
    seen = set()
    for name in MODULES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and id(obj) not in seen:
                seen.add(id(obj))
                yield pytest.param(obj, id=f"{name}.{attr}")


def public_callables():
    return list(_public_callables())


def test_there_are_public_callables_to_check():
    assert len(public_callables()) > 60


@pytest.mark.parametrize("obj", public_callables())
def test_every_public_function_and_class_has_a_docstring_with_an_example(obj):
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{obj.__qualname__} has no docstring"
    if inspect.isclass(obj) and issubclass(obj, Exception):
        return
    assert "Examples\n--------" in doc or "example: :class:" in doc, f"{obj.__qualname__} has no Examples section"


@pytest.mark.parametrize("obj", [p for p in public_callables() if inspect.isfunction(p.values[0])])
def test_every_argument_of_a_public_function_is_documented(obj):
    doc = inspect.getdoc(obj)
    parameters = doc.split("Parameters\n----------", 1)[1] if "Parameters\n----------" in doc else ""
    for name in inspect.signature(obj).parameters:
        if name in ("args", "kwargs"):
            continue
        assert name in parameters, f"{obj.__qualname__}: argument {name!r} is not in its Parameters section"


def test_every_module_declares_its_public_names():
    for name in MODULES:
        module = importlib.import_module(name)
        assert module.__all__, name
        for attr in module.__all__:
            assert hasattr(module, attr), f"{name}.__all__ lists missing {attr}"


def test_implementation_modules_are_private_and_re_exported():
    for package in SUBPACKAGES:
        module = importlib.import_module(package)
        for info in pkgutil.iter_modules(module.__path__):
            assert info.name.startswith("_"), f"{package}.{info.name} should be private (re-export its names)"


def test_no_public_name_shadows_a_submodule():
    # `pendulum.simulate` must be the function, and the module it lives in must be reachable by its own name.
    for name in pendulum.__all__:
        module = sys.modules.get(f"pendulum.{name}")
        assert module is None or getattr(pendulum, name) is module, f"pendulum.{name} hides the module of that name"


def test_top_level_exports_every_module_public_name_it_lists():
    assert sorted(set(pendulum.__all__)) == sorted(pendulum.__all__)
    for name in pendulum.__all__:
        assert hasattr(pendulum, name)


def test_no_private_helper_is_imported_across_subpackages():
    # A subpackage may use its own private modules; from another subpackage only public names.
    import ast
    from pathlib import Path

    root = Path(pendulum.__file__).parent
    for path in root.rglob("*.py"):
        owner = path.relative_to(root).parts[0] if len(path.relative_to(root).parts) > 1 else None
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("pendulum."):
                parts = node.module.split(".")
                target = parts[1]
                private = any(p.startswith("_") for p in parts[2:]) or any(a.name.startswith("_") for a in node.names)
                if private and target != owner and target not in ("_validate", "generated"):
                    pytest.fail(f"{path.relative_to(root)} imports private {node.module} from another subpackage")
