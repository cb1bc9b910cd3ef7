"""The package around the extension: exports, docstrings, committed stubs in step with the module."""

import ast
import pathlib

import cvomni
from cvomni import _cvomni

# the stubs next to the extension: the build copies python/cvomni/_cvomni.pyi there, the wheel ships it
STUB = pathlib.Path(_cvomni.__file__).resolve().parent / "_cvomni.pyi"

API = ["OmniCamera", "findOmniEssential", "recoverOmniPose", "polyeig", "omniEpipolarError",
       "OMNI_RANSAC", "OMNI_LMEDS", "OMNI_LEAST_SQUARES", "RANSAC", "LMEDS", "LEAST_SQUARES"]


def test_contract_names_are_exported():
    for name in API:
        assert hasattr(cvomni, name), name
        assert name in cvomni.__all__
    assert cvomni.__version__


def test_everything_has_a_docstring():
    public = [getattr(_cvomni, n) for n in dir(_cvomni) if not n.startswith("_")]
    for obj in public:
        if isinstance(obj, int):
            continue
        doc = obj.__doc__ or ""
        assert len(doc.strip()) > 40, f"{obj!r} lacks a docstring"
    for name in dir(cvomni.OmniCamera):
        if name.startswith("_"):
            continue
        assert (getattr(cvomni.OmniCamera, name).__doc__ or "").strip(), f"OmniCamera.{name} lacks a docstring"


def stub_names(tree):
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names - {"__all__"}


def test_committed_stubs_match_the_module():
    # regenerate with scripts/gen_stubs.sh after changing the bindings
    tree = ast.parse(STUB.read_text())
    module = {n for n in dir(_cvomni) if not n.startswith("_")}
    hint = "python/cvomni/_cvomni.pyi is out of date: run scripts/gen_stubs.sh <build> after changing bindings"
    assert stub_names(tree) == module, (hint, sorted(stub_names(tree) ^ module))
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "OmniCamera")
    stub_members = {n.name for n in cls.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
    members = {n for n in dir(cvomni.OmniCamera) if not n.startswith("_")}
    assert stub_members == members, hint
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}

    def stub_fields(name):  # the fields of a class of the stub, those of its bases in the stub included
        c = classes[name]
        own = {n.name for n in c.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
        for base in c.bases:
            if isinstance(base, ast.Name) and base.id in classes:
                own |= stub_fields(base.id)
        return own

    for name in ("OmniEssentialParams", "RefineOptions", "RobustOptions", "BundleOptions"):
        assert stub_fields(name) == {n for n in dir(getattr(cvomni, name)) if not n.startswith("_")}, (hint, name)
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "findOmniEssential")
    # the positional-or-keyword parameters, then "*" and the keyword-only ones (return_info), as the docstring lists them
    stub_args = [a.arg for a in fn.args.args] + (["*"] + [a.arg for a in fn.args.kwonlyargs] if fn.args.kwonlyargs else [])
    assert stub_args == [  # noqa: E501 (the keyword list of the bound function)
        a.split(":")[0].strip() for a in cvomni.findOmniEssential.__doc__.splitlines()[0].split("(", 1)[1].rsplit(")", 1)[0].split(", ")
    ]
