"""Sphinx extension of this documentation.

* Inline code that names an object of the project (```gels.element_block.corner_f1```, as
  docs/model.md and the guide write them) becomes a cross-reference into the API
  reference, to the module that defines the object (a name re-exported by a package is
  followed to its home).  A name that does not resolve is a warning, so the ``-W``
  build fails on it.
* Before reading, it writes the scene-key reference ``guide/_scene_keys.md`` from
  :mod:`experiments.scenes.key_docs`, that is from the one declaration of every key
  (:mod:`experiments.scenes.keys`) that the readers read with.
* After the notebooks have run, it logs each one's execution time.
* A ``py`` cross-reference in a docstring that Sphinx does not find is followed the way
  Python would follow the name (:func:`resolve_missing`).
* The numba kernels are documented as the Python functions they compile
  (``numba.config.DISABLE_JIT`` in this process only; the notebooks' kernels compile).
"""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import numba
from docutils import nodes
from sphinx import addnodes
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

numba.config.DISABLE_JIT = True  # before any project module is imported

logger = logging.getLogger(__name__)
PACKAGES = ("gel_errors", "gels", "solution_field", "chemotaxis", "experiments", "analysis",
            "studies")
NAME = re.compile(r"^(?:%s)(?:\.[A-Za-z_][A-Za-z0-9_]*)+$" % "|".join(PACKAGES))


def resolve(dotted: str):
    """``(object, canonical dotted name)`` of a project name, or ``(None, None)``."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        rest = parts[cut:]
        for n, attr in enumerate(rest):
            if not hasattr(obj, attr):
                if n == len(rest) - 1 and n > 0:  # an instance attribute of a class
                    _, owner = resolve(".".join(parts[:cut] + rest[:n]))
                    return None, owner and f"{owner}.{attr}"
                return None, None
            obj = getattr(obj, attr)
        if not rest:  # a module: by its own name (an old name of chemotaxis.MOVED is the new)
            return obj, obj.__name__
        home = getattr(obj, "__module__", None)
        qualname = getattr(obj, "__qualname__", None)
        if home and qualname and home.split(".")[0] in PACKAGES:
            return obj, f"{home}.{qualname}"
        return obj, dotted
    return None, None


def _names_a_module_of_a_package(text: str) -> bool:
    """True if ``text`` starts with a package and one of its modules or attributes."""
    package, first = text.split(".")[:2]
    module = importlib.import_module(package)
    if hasattr(module, first):
        return True
    return importlib.util.find_spec(f"{package}.{first}") is not None


class ProjectNames(SphinxTransform):
    """Inline literals naming a project object become ``py:obj`` cross-references."""

    default_priority = 5

    def apply(self):
        for literal in list(self.document.findall(nodes.literal)):
            if isinstance(literal.parent, (addnodes.pending_xref, nodes.reference)):
                continue
            text = literal.astext()
            if not NAME.match(text):
                continue
            if not _names_a_module_of_a_package(text):
                continue  # a file name such as analysis.txt
            obj, target = resolve(text)
            if target is None or obj is None:
                logger.warning(f"{text!r} names no object of the project",
                               location=literal)
                continue
            ref = addnodes.pending_xref("", nodes.literal(text, text), refdomain="py",
                                        reftype="obj", reftarget=target, refexplicit=True,
                                        refwarn=True, refdoc=self.env.docname)
            literal.replace_self(ref)


def resolve_missing(app, env, node, contnode):
    """A ``py`` reference Sphinx did not find, followed as Python would: a name re-exported
    by a package to the module that defines it, a short name in a docstring to the object
    its module (or class) sees under that name.  Still unresolved: Sphinx warns."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    module, cls = node.get("py:module"), node.get("py:class")
    candidates = [target]
    if module and cls:
        candidates.append(f"{module}.{cls}.{target}")
    if module:
        candidates.append(f"{module}.{target}")
    domain = env.domains["py"]
    for name in candidates:
        if not NAME.match(name):
            continue
        _, canonical = resolve(name)
        if canonical is None:
            continue
        # the object, or the module or class it sits in (constants and attributes are
        # listed with their module or class, not as entries of their own)
        for where in (canonical, canonical.rpartition(".")[0]):
            if where in domain.objects:
                return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", where,
                                           node, contnode)
    # as Sphinx's own search for ".name": the one documented object whose name ends so
    ending = [name for name in domain.objects if name.endswith("." + target)]
    if len(ending) == 1:
        return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", ending[0], node,
                                   contnode)
    return None


def write_scene_keys(app):
    from experiments.scenes import key_docs as scene_key_docs

    out = Path(app.srcdir) / "guide" / "_scene_keys.md"
    text = scene_key_docs.markdown_tables()
    if not out.is_file() or out.read_text() != text:
        out.write_text(text)


def log_notebook_times(app, env):
    from myst_nb.sphinx_ import NbMetadataCollector

    for docname in sorted(env.found_docs):
        data = NbMetadataCollector.get_doc_data(env).get(docname, {}).get("exec_data")
        if data:
            logger.info(f"notebook {docname}: executed in {data.get('runtime', 0.0):.1f} s "
                        f"({data.get('method')}, {'ok' if data.get('succeeded') else 'FAILED'})")
    return []


def setup(app):
    app.add_transform(ProjectNames)
    app.connect("builder-inited", write_scene_keys)
    app.connect("missing-reference", resolve_missing)
    app.connect("env-updated", log_notebook_times)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
