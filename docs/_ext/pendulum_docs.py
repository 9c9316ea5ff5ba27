"""Sphinx extension of the pendulum docs: pages written from the package at build time, never by hand.

- :func:`write_api_pages`: one page per public module (``pendulum`` and each subpackage), with an
  autosummary table (and a generated stub page) for every name of its ``__all__``. A name that is
  re-exported is documented once, where a user imports it from (``pendulum.simulate``); the
  subpackage's own stub page for it (``pendulum.simulation.simulate``) says so and links there.
- ``.. pendulum-conditions:: FORM EQUILIBRIUM``: the exact stability conditions, typeset from the
  strings that derive/ emitted into ``generated/conditions.py`` (CONDITIONS, SYMBOLS).
- ``.. pendulum-bench::``: the benchmark tables, rendered from ``bench/results.json`` by
  ``bench/report.py`` (the same rendering as the README's benchmark section).
- MathJax from the ``sphinx-mathjax-offline`` package, copied into the site: no CDN.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import json
import re
import shutil
import sys
from pathlib import Path
from typing import ClassVar

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

DOCS = Path(__file__).resolve().parent.parent
ROOT = DOCS.parent

#: The public modules, in the order a re-exported name is looked up for its canonical page.
#: pendulum.studies and pendulum.envs (the Gymnasium extra) are listed when they exist.
BASE_MODULES = (
    "pendulum",
    "pendulum.model",
    "pendulum.simulation",
    "pendulum.stability",
    "pendulum.paper",
)
OPTIONAL_MODULES = ("pendulum.studies", "pendulum.envs", "pendulum.optimal")

#: The MathJax bundle: SVG output needs no web fonts.
MATHJAX_FILE = "tex-svg.js"


def public_modules() -> list[str]:
    """The documented modules: the base ones, and the optional ones that exist in this checkout."""
    found = []
    for name in OPTIONAL_MODULES:
        try:
            spec = importlib.util.find_spec(name)
        except ModuleNotFoundError:
            spec = None
        # a package being written may exist without its __init__ or __all__ yet: document it once it has them
        if spec is not None and spec.origin is not None and hasattr(_try_import(name), "__all__"):
            found.append(name)
    return [*BASE_MODULES, *found]


def _try_import(name: str):
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def public_names(module_name: str) -> list[str]:
    return list(importlib.import_module(module_name).__all__)


def canonical(fullname: str) -> str:
    """Where the object named ``fullname`` is documented: the first public module that exports it."""
    module_name, _, name = fullname.rpartition(".")
    obj = getattr(importlib.import_module(module_name), name)
    for candidate in public_modules():
        module = importlib.import_module(candidate)
        if name in getattr(module, "__all__", ()) and getattr(module, name) is obj:
            return f"{candidate}.{name}"
    return fullname


def data_doc(fullname: str) -> str:
    """The ``#:`` comment of a module-level constant, from the module that defines it ("" if none)."""
    from sphinx.pycode import ModuleAnalyzer

    module_name, _, name = fullname.rpartition(".")
    obj = getattr(importlib.import_module(module_name), name)
    for mod_name in sorted(m for m in sys.modules if m == "pendulum" or m.startswith("pendulum.")):
        module = sys.modules[mod_name]
        if module is None or vars(module).get(name, _MISSING) is not obj:
            continue
        try:
            docs = ModuleAnalyzer.for_module(mod_name).find_attr_docs()
        except Exception:  # a module without source (none here); look further
            continue
        if ("", name) in docs:
            return "\n".join(docs[("", name)]).strip()
    return ""


_MISSING = object()


def short_repr(fullname: str, limit: int = 160) -> str:
    """A one-line repr of a constant, cut to ``limit`` characters."""
    module_name, _, name = fullname.rpartition(".")
    text = " ".join(repr(getattr(importlib.import_module(module_name), name)).split())
    return text if len(text) <= limit else text[: limit - 5] + " ...)"


def kind(fullname: str) -> str:
    """The autodoc directive for an object: function, class, exception or data."""
    module_name, _, name = fullname.rpartition(".")
    obj = getattr(importlib.import_module(module_name), name)
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj) and not isinstance(obj, (tuple, dict, list)):
        return "function"
    return "data"


def summary(fullname: str) -> str:
    """The first sentence of an object's documentation (its docstring, or the ``#:`` comment of a constant)."""
    module_name, _, name = fullname.rpartition(".")
    obj = getattr(importlib.import_module(module_name), name)
    text = data_doc(fullname) if kind(fullname) == "data" else (inspect.getdoc(obj) or "")
    first = text.strip().split("\n\n")[0].replace("\n", " ")
    return first


def write_api_pages(srcdir: Path) -> list[str]:
    """Write ``api/index.rst`` and one page per public module; return the module names."""
    api = srcdir / "api"
    api.mkdir(exist_ok=True)
    modules = public_modules()
    written = {"index.rst"}
    index = [
        "API reference",
        "=============",
        "",
        "Every name in the ``__all__`` of :mod:`pendulum` and of each subpackage has a page. A name "
        "that a subpackage re-exports to the top level (``pendulum.simulation.simulate`` is "
        "``pendulum.simulate``) is documented once, under the name you import it by; the subpackage's "
        "page lists it and links there.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *[f"   {name}" for name in modules],
        "",
    ]
    _write_if_changed(api / "index.rst", "\n".join(index))
    # A name that left an __all__ leaves its stub page too (a stale stub would document, or fail to import, it).
    current = {f"{m}.{n}" for m in modules for n in public_names(m)}
    for stale in (api / "generated").glob("*.rst") if (api / "generated").is_dir() else ():
        if stale.stem not in current:
            stale.unlink()
    for stale in api.glob("pendulum*.rst"):
        if stale.stem not in modules:
            stale.unlink()
    for module_name in modules:
        lines = [
            module_name,
            "=" * len(module_name),
            "",
            f".. automodule:: {module_name}",
            "   :no-members:",
            "",
            f".. currentmodule:: {module_name}",
            "",
        ]
        names = public_names(module_name)
        own = [n for n in names if canonical(f"{module_name}.{n}") == f"{module_name}.{n}"]
        elsewhere = [n for n in names if n not in own]
        (api / "generated").mkdir(exist_ok=True)
        if elsewhere:
            title = "The main names"
            lines += [
                title,
                "-" * len(title),
                "",
                f"What a user calls first: these names of ``{module_name}.__all__`` are also importable from "
                ":mod:`pendulum` and are documented there.",
                "",
                ".. list-table::",
                "   :widths: 40 60",
                "",
            ]
            for n in elsewhere:
                target = canonical(f"{module_name}.{n}")
                role = {"function": "func", "class": "class", "exception": "exc", "data": "data"}[kind(target)]
                lines += [f"   * - :{role}:`{module_name}.{n} <{target}>`", f"     - {_rst_inline(summary(target))}"]
            lines += ["", ".. toctree::", "   :hidden:", ""]
            lines += [f"   generated/{module_name}.{n}" for n in elsewhere]
            lines.append("")
            for n in elsewhere:
                full, target = f"{module_name}.{n}", canonical(f"{module_name}.{n}")
                role = {"function": "func", "class": "class", "exception": "exc", "data": "data"}[kind(target)]
                page = [
                    _title(full),
                    "=" * len(_title(full)),
                    "",
                    f"``{full}`` is :{role}:`{target}`, the same object, documented there.",
                    "",
                ]
                _write_if_changed(api / "generated" / f"{full}.rst", "\n".join(page))
                written.add(f"generated/{full}.rst")
        groups = (("Classes", ("class",)), ("Exceptions", ("exception",)), ("Functions", ("function",)))
        for title, kinds in groups:
            chosen = [n for n in own if kind(f"{module_name}.{n}") in kinds]
            if not chosen:
                continue
            lines += [
                title,
                "-" * len(title),
                "",
                ".. autosummary::",
                "   :toctree: generated",
                "   :template: pendulum",
                "   :nosignatures:",
                "",
            ]
            lines += [f"   {n}" for n in chosen]
            lines.append("")
        # Constants: autosummary would summarise a tuple by tuple's own docstring; the table and the
        # stub pages are written here from the constants' ``#:`` comments.
        constants = [n for n in own if kind(f"{module_name}.{n}") == "data"]
        if constants:
            lines += ["Constants", "---------", "", ".. list-table::", "   :widths: 40 60", ""]
            for n in constants:
                lines += [f"   * - :data:`{n}`", f"     - {_rst_inline(summary(f'{module_name}.{n}'))}"]
            lines += ["", ".. toctree::", "   :hidden:", ""]
            lines += [f"   generated/{module_name}.{n}" for n in constants]
            lines.append("")
            for n in constants:
                full = f"{module_name}.{n}"
                doc = "\n".join("   " + line if line else "" for line in _rst_inline(data_doc(full)).splitlines())
                page = [
                    _title(full),
                    "=" * len(_title(full)),
                    "",
                    f".. currentmodule:: {module_name}",
                    "",
                    f".. py:data:: {n}",
                    f"   :value: {short_repr(full)}",
                    "",
                    doc,
                    "",
                ]
                _write_if_changed(api / "generated" / f"{full}.rst", "\n".join(page))
        _write_if_changed(api / f"{module_name}.rst", "\n".join(lines))
        written.add(f"{module_name}.rst")
    return modules


def _title(name: str) -> str:
    return name.replace("_", "\\_")


def _rst_inline(text: str) -> str:
    """A docstring's first sentence, safe to put in a table cell."""
    return text.replace("|", "\\|") or " "


def _write_if_changed(path: Path, text: str) -> None:
    """Write only when different, so that Sphinx does not rebuild an unchanged page."""
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


# ---------------------------------------------------------------------------------------------
# The stability conditions, from generated/conditions.py


def conditions_rst(form: str, equilibrium: str) -> list[str]:
    """reStructuredText (math blocks) of one equilibrium's emitted conditions.

    Only the presentation is chosen here: the denominator ``J (M + m) + M m l^2`` is written ``D``,
    numerators are collected in the gains, and ``Delta3 > 0`` is shown as the bound on one gain
    that derive/ emitted (``delta3_bound``).
    """
    import sympy

    from pendulum.generated.conditions import CONDITIONS, SYMBOLS

    symbols = {name: sympy.Symbol(name) for name in SYMBOLS["unified"]}
    M, m, l, J = (symbols[n] for n in ("M", "m", "l", "J"))
    gains = [symbols[f"k{i}"] for i in range(1, 5)]
    D, D_expr = sympy.Symbol("D"), sympy.expand(J * M + J * m + M * l**2 * m)
    emitted = CONDITIONS["unified"][form][equilibrium]

    def tex(expr) -> str:
        return sympy.latex(expr, symbol_names={symbols["beta"]: r"\beta"})

    def parse(text: str):
        return sympy.sympify(text, locals=symbols)

    def collected(expr):
        return sympy.collect(sympy.expand(expr), gains, sympy.factor)

    def fraction(expr) -> str:
        numerator, denominator = sympy.fraction(sympy.together(expr))
        numerator, denominator = collected(numerator), sympy.factor(denominator)
        for power in (1, 2, 3):
            if sympy.expand(denominator - D_expr**power) == 0:
                denominator = D**power
        return tex(numerator) if denominator == 1 else rf"\frac{{{tex(numerator)}}}{{{tex(denominator)}}}"

    coeffs = [parse(t) for t in emitted["charpoly"]]
    general = any(sympy.expand(sympy.fraction(sympy.together(c))[1] - D_expr) == 0 for c in coeffs[1:])
    lines = [
        "Characteristic polynomial :math:`p(s) = s^4 + a_1 s^3 + a_2 s^2 + a_3 s + a_4` of the linearised "
        "closed loop" + (", with :math:`D = J(M + m) + M m l^2`:" if general else ":"),
        "",
        ".. math::",
        "",
        "   \\begin{aligned}",
    ]
    lines += [f"   a_{i} &= {fraction(c)}" + (r" \\" if i < 4 else "") for i, c in enumerate(coeffs[1:], start=1)]
    lines += ["   \\end{aligned}", ""]
    pattern = []
    for power, (sign, decider) in zip(range(4, -1, -1), emitted["descartes"], strict=True):
        expr = parse(decider) * (-1 if sign == "-" else 1)
        value = "+" if expr == 1 else rf"\operatorname{{sign}}\left({tex(collected(expr))}\right)"
        pattern.append(rf"   s^{power}&:\ {value}")
    lines += [
        "Descartes sign pattern of the coefficients (each has the sign shown, times a positive factor):",
        "",
        ".. math::",
        "",
        "   \\begin{aligned}",
        " \\\\\n".join(pattern),
        "   \\end{aligned}",
        "",
        "Routh-Hurwitz: the equilibrium is locally asymptotically stable if and only if all of",
        "",
        ".. math::",
        "",
        "   \\begin{aligned}",
    ]
    rows = []
    for name, text in emitted["explicit"].items():
        lhs = {"Delta2": r"\Delta_2", "Delta3": r"\Delta_3"}.get(name, f"a_{name[1:]}")
        relation = parse(text)
        if name == "Delta3" and emitted.get("delta3_bound"):
            gain, terms = emitted["delta3_bound"]
            parts = []
            for num, den in terms:
                n, d = (sympy.factor(parse(t)).subs(D_expr, D) for t in (num, den))
                parts.append(tex(n) if d == 1 else rf"\frac{{{tex(n)}}}{{{tex(d)}}}")
            rhs = rf"{tex(symbols[gain])} > " + " + ".join(parts).replace("+ -", "- ")
        elif relation.lhs in gains:
            rhs = tex(relation.func(relation.lhs, sympy.factor(relation.rhs)))
        else:
            rhs = tex(relation.func(collected(relation.lhs), relation.rhs))
        rows.append(rf"   {lhs} > 0 &\iff {rhs}")
    lines += [" \\\\\n".join(rows), "   \\end{aligned}", ""]
    return lines


class ConditionsDirective(SphinxDirective):
    """``.. pendulum-conditions:: general up``: the emitted conditions of one equilibrium, typeset."""

    required_arguments = 2
    has_content = False

    def run(self):
        form, equilibrium = self.arguments
        self.env.note_dependency(str(ROOT / "generated" / "conditions.py"))
        return self._parse(conditions_rst(form, equilibrium))

    def _parse(self, lines: list[str]):
        container = nodes.container()
        self.state.nested_parse(StringList(lines, source="generated/conditions.py"), self.content_offset, container)
        return container.children


# ---------------------------------------------------------------------------------------------
# The benchmarks, from bench/results.json through bench/report.py


def markdown_to_rst(text: str) -> list[str]:
    """The Markdown that bench/report.py writes (paragraphs, ``**bold**``, `code`, pipe tables), as RST."""
    out: list[str] = []
    table: list[list[str]] = []

    def inline(cell: str) -> str:
        cell = cell.replace("\\|", "|")
        return re.sub(r"`([^`]+)`", r"``\1``", cell) or " "

    def flush():
        if not table:
            return
        header, body = table[0], [row for row in table[1:] if not set("".join(row)) <= set("-: ")]
        out.extend([".. list-table::", "   :header-rows: 1", ""])
        for row in [header, *body]:
            out.append(f"   * - {inline(row[0])}")
            out.extend(f"     - {inline(cell)}" for cell in row[1:])
        out.append("")
        table.clear()

    for line in text.splitlines():
        if line.startswith("<!--"):
            continue
        if line.startswith("|"):
            table.append([cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]])
            continue
        flush()
        out.append(inline(line) if line.strip() else "")
    flush()
    return out


class BenchDirective(SphinxDirective):
    """``.. pendulum-bench::``: the README's benchmark section, from bench/results.json."""

    has_content = False
    option_spec: ClassVar[dict] = {"results": directives.unchanged}

    def run(self):
        sys.path.insert(0, str(ROOT))
        from bench import report

        results_path = Path(self.options.get("results", report.RESULTS))
        self.env.note_dependency(str(results_path))
        self.env.note_dependency(str(ROOT / "bench" / "report.py"))
        lines = markdown_to_rst(report.render(json.loads(results_path.read_text())))
        container = nodes.container()
        self.state.nested_parse(StringList(lines, source=str(results_path)), self.content_offset, container)
        return container.children


# ---------------------------------------------------------------------------------------------
# The gallery: the package's figure functions return a matplotlib Figure without pyplot (the house
# style), which sphinx-gallery's matplotlib scraper does not see; this one saves those Figures.


class FigureScraper:
    """A sphinx-gallery image scraper for the ``Figure`` objects that an example holds in a variable."""

    def __init__(self):
        self._saved: set[tuple[str, int]] = set()

    def __repr__(self) -> str:  # sphinx-gallery and Sphinx show the config; keep it stable across builds
        return "pendulum_docs.FigureScraper()"

    def __call__(self, block, block_vars, gallery_conf) -> str:
        from matplotlib.figure import Figure
        from sphinx_gallery.scrapers import figure_rst

        source = str(block_vars.get("src_file", ""))
        paths = []
        for value in list(block_vars["example_globals"].values()):
            key = (source, id(value))
            if not isinstance(value, Figure) or key in self._saved:
                continue
            self._saved.add(key)
            if value.canvas.manager is not None:
                continue  # a pyplot figure: the matplotlib scraper (after this one) shows it
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
        return figure_rst(paths, gallery_conf["src_dir"])


# ---------------------------------------------------------------------------------------------
# The command line, for sphinx-argparse


def _plain(text):
    """Plain help text (written for a terminal) made safe for reStructuredText: ``|x|`` is not a substitution."""
    return re.sub(r"([|*`\\])", r"\\\1", text) if isinstance(text, str) else text


def cli_parser():
    """:func:`pendulum.cli.build_parser`, its help and descriptions escaped for reStructuredText."""
    import argparse

    from pendulum.cli import build_parser

    def walk(parser: argparse.ArgumentParser) -> None:
        parser.description = _plain(parser.description)
        parser.epilog = _plain(parser.epilog)
        for action in parser._actions:
            action.help = _plain(action.help)
            if isinstance(action, argparse._SubParsersAction):
                for choice in action._choices_actions:
                    choice.help = _plain(choice.help)
                for sub in action.choices.values():
                    walk(sub)

    parser = build_parser()
    walk(parser)
    return parser


# ---------------------------------------------------------------------------------------------


class IfModuleDirective(SphinxDirective):
    """``.. pendulum-if-module:: pendulum.studies``: the content only where that module is documented.

    Decided when the page is read, so that a link in the content that is left out is never resolved
    (``.. only::`` resolves the links of both branches first, and warns on the missing one).
    ``pendulum-unless-module`` is the other branch.
    """

    required_arguments = 1
    has_content = True
    negate = False

    def run(self):
        present = self.arguments[0] in public_modules()
        if present == self.negate:
            return []
        container = nodes.container()
        self.state.nested_parse(self.content, self.content_offset, container)
        return container.children


class UnlessModuleDirective(IfModuleDirective):
    negate = True


# ---------------------------------------------------------------------------------------------


def _copy_mathjax(app, exception) -> None:
    """Put MathJax (one self-contained file) into the site's _static: nothing is fetched from a CDN."""
    if exception is not None or app.builder.format != "html":
        return
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    source = Path(spec.origin).parent / "static" / "mathjax" / MATHJAX_FILE
    target = Path(app.outdir) / "_static" / "mathjax" / MATHJAX_FILE
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)


def setup(app):
    if importlib.util.find_spec("sphinx-mathjax-offline") is None:
        raise RuntimeError(
            "the docs need the sphinx-mathjax-offline package for MathJax without a network: "
            'pip install -e ".[docs]" (or: make docs)'
        )
    app.add_directive("pendulum-conditions", ConditionsDirective)
    app.add_directive("pendulum-bench", BenchDirective)
    app.add_directive("pendulum-if-module", IfModuleDirective)
    app.add_directive("pendulum-unless-module", UnlessModuleDirective)
    app.connect("build-finished", _copy_mathjax)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
