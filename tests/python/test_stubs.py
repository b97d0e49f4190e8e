"""The type stubs (smc/_core.pyi) describe the module as built: every public name and every
public member of each class in both, and every function and class documented."""

import ast
import inspect
import pathlib

import smc
import smc._core as core

STUB = pathlib.Path(core.__file__).with_name("_core.pyi")
ALIASES = {"ArrayLike", "Array", "BoolArray", "GainValue", "LogInput"}  # the stub's own helpers


def stub_tree():
    return ast.parse(STUB.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def stub_members(node):
    names = set()
    for item in node.body:
        if isinstance(item, (ast.FunctionDef, ast.ClassDef)):
            names.add(item.name)
        elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
            names.add(item.target.id)
    return public(names)


def test_every_module_name_is_in_the_stub_and_back():
    tree = stub_tree()
    in_stub = stub_members(tree) - ALIASES
    in_module = public(dir(core))
    assert in_module - in_stub == set(), "missing from _core.pyi"
    assert in_stub - in_module == set(), "in _core.pyi but not in the module"


def test_every_class_member_is_in_the_stub_and_back():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(core, node.name)
        in_module = public(n for n in vars(cls) if not n.startswith("__"))
        if issubclass(cls, BaseException):
            in_module = set()  # attributes set per instance (source, line, field, gain)
        in_stub = stub_members(node)
        if issubclass(cls, BaseException):
            in_stub = set()
        assert in_module - in_stub == set(), f"{node.name}: missing from _core.pyi"
        assert in_stub - in_module == set(), f"{node.name}: in _core.pyi, not in the module"


def test_everything_is_documented():
    for name in public(dir(core)):
        obj = getattr(core, name)
        if inspect.isclass(obj) or callable(obj):
            assert (obj.__doc__ or "").strip(), f"{name} has no docstring"


def test_package_reexports_the_module():
    assert smc.load_robot is core.load_robot
    assert smc.__version__ == core.__version__
    assert (pathlib.Path(smc.__file__).parent / "py.typed").exists()
