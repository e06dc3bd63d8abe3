"""The type stubs describe the module that is really there."""

import ast
import inspect
import pathlib

import looming
import looming._looming as native

STUBS = pathlib.Path(looming.__file__).with_name("_looming.pyi")


def stub_tree():
    return ast.parse(STUBS.read_text())


def stub_signature(node):
    """{parameter: default literal or None} of a stub function."""
    args = node.args
    names = [a.arg for a in args.args if a.arg != "self"]
    defaults = [None] * (len(names) - len(args.defaults)) + [ast.literal_eval(d) for d in args.defaults]
    result = dict(zip(names, defaults))
    for arg, default in zip(args.kwonlyargs, args.kw_defaults):
        result[arg.arg] = None if default is None else ast.literal_eval(default)
    return result


def runtime_signature(function):
    return {
        name: (None if p.default is inspect.Parameter.empty else p.default)
        for name, p in inspect.signature(function).parameters.items()
        if p.kind is not inspect.Parameter.VAR_KEYWORD and name != "self"
    }


def test_every_public_name_has_a_stub_and_every_stub_exists():
    tree = stub_tree()
    stubbed = {
        node.name for node in tree.body if isinstance(node, (ast.ClassDef, ast.FunctionDef))
    } | {
        node.target.id for node in tree.body if isinstance(node, ast.AnnAssign)
    }
    public = {name for name in dir(native) if not name.startswith("_")} | {"__version__"}
    assert stubbed == public
    assert set(looming.__all__) == public


def same_parameters(stub, runtime):
    """Same names; defaults equal where the runtime signature shows them
    (pyo3 shows `...` for a default that is a Rust constant)."""
    assert list(stub) == list(runtime)
    for name, default in runtime.items():
        if default is not Ellipsis:
            assert stub[name] == default, name


def test_function_and_constructor_signatures_match_the_stubs():
    tree = stub_tree()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    methods = {
        (c.name, n.name): n
        for c in tree.body
        if isinstance(c, ast.ClassDef)
        for n in c.body
        if isinstance(n, ast.FunctionDef)
    }
    for name in ("estimate", "divergence", "simulate"):
        same_parameters(stub_signature(functions[name]), runtime_signature(getattr(looming, name)))
    same_parameters(stub_signature(methods[("Ekf", "__init__")]), runtime_signature(looming.Ekf))
    same_parameters(stub_signature(methods[("Ekf", "step")]), runtime_signature(looming.Ekf.step))


def test_the_stubs_defaults_are_the_real_defaults():
    """Passing every stub default explicitly changes nothing."""
    tree = stub_tree()
    estimate_stub = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "estimate")
    defaults = {k: v for k, v in stub_signature(estimate_stub).items() if k not in ("t", "divergence", "accel")}
    t, d, a = [0.0, 0.1, 0.2, 0.3], [-0.1, float("nan"), -0.12, -0.13], [0.2, 0.0, -0.2, 0.0]
    for bias in ("ekf", "ekf-bias"):
        implicit = looming.estimate(t, d, a, filter=bias)
        explicit = looming.estimate(t, d, a, **{**defaults, "filter": bias})
        for column in implicit:
            assert implicit[column].tobytes() == explicit[column].tobytes(), column
    ekf_stub = next(
        n for c in tree.body if isinstance(c, ast.ClassDef) and c.name == "Ekf"
        for n in c.body if isinstance(n, ast.FunctionDef) and n.name == "__init__"
    )
    ekf_defaults = {k: v for k, v in stub_signature(ekf_stub).items() if k != "height0"}
    for bias in ("ekf", "ekf-bias"):
        implicit = looming.Ekf(1.5, filter=bias)
        explicit = looming.Ekf(1.5, **{**ekf_defaults, "filter": bias})
        for tk, dk, ak in zip(t, d, a):
            assert repr(implicit.step(tk, ak, dk)) == repr(explicit.step(tk, ak, dk))


def test_public_items_have_docstrings():
    for name in looming.__all__:
        item = getattr(looming, name)
        if callable(item):
            assert item.__doc__, name
