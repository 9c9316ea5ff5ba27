"""``pendulum conditions``: the exact stability conditions of both equilibria, symbolically.

Reads what ``derive/`` emitted (``pendulum.generated.conditions``) and never
re-derives: SymPy is imported only to parse, substitute and print those
strings.  ``--params`` substitutes a plant (unspecified values take the
paper's: M = m = 1, l = 0.3, g = 9.81, beta = 1e-4, J = m l^2/3), ``--gains``
also evaluates every condition and prints the eigenvalues.  ``--plant`` picks
the plant, and with it the law whose conditions derive/ emitted for it: law (9)
on the cart-pole (the default), its analogue :class:`pendulum.FurutaUnified`
on the Furuta pendulum.
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass

from pendulum.commands._options import parse_assignments
from pendulum.errors import InputError
from pendulum.model import EMITTED_CONTROLLERS, FurutaUnified, Plant, Unified, plant, reference_gain

#: The controller class of each law whose conditions derive/ emits (``--gains`` builds it).
_CONTROLLER_CLASSES = {"unified": Unified, "furuta_unified": FurutaUnified}


@dataclass(frozen=True)
class _Law:
    """The law whose conditions are printed for one plant, and the words the report uses for it."""

    name: str
    plant: Plant
    controller: type
    title: str
    heading: str
    general: str
    others: str

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.plant.parameters)

    @property
    def linear_gains(self) -> tuple[str, ...]:
        return tuple(EMITTED_CONTROLLERS[self.name]["linear_gains"])

    def where(self, which: str) -> str:
        """``upright equilibrium (theta = 0, x = x_ref, at rest)`` in the plant's names."""
        angle = self.plant.state_names[self.plant.roles.angles[0]]
        reference = reference_gain(self.controller())
        at = "upright equilibrium ({} = 0" if which == "up" else "hanging equilibrium ({} = pi"
        return at.format(angle) + f", {self.plant.track} = {reference}, at rest)"


def _law(plant_name: str) -> _Law:
    """The analysed law of ``--plant`` (an InputError names the plants that have one)."""
    try:
        chosen = plant(plant_name)
    except InputError as error:
        raise InputError(f"--plant: {error}") from None
    analysed = [name for name, spec in EMITTED_CONTROLLERS.items() if spec["equilibria"]]
    laws = [name for name in analysed if EMITTED_CONTROLLERS[name]["plant"] == chosen.name]
    if not laws or laws[0] not in _CONTROLLER_CLASSES:
        having = ", ".join(sorted({EMITTED_CONTROLLERS[name]["plant"] for name in analysed}))
        raise InputError(
            f"--plant: derive/ emits no stability conditions for the {chosen.name!r} plant; it does for {having}"
        )
    name = laws[0]
    if name == "unified":  # the paper's law, in the paper's words
        title = "Stability conditions of the unified closed loop, law (9), linearised as in eq. (11)."
        return _Law(name, chosen, Unified, title, "Stability conditions of the unified closed loop", "any J and beta",
                    "the paper's")  # fmt: skip
    summary = EMITTED_CONTROLLERS[name]["summary"]  # "The Furuta analogue of law (9), tau = ..."
    described, controller = summary[0].lower() + summary[1:], _CONTROLLER_CLASSES[name]
    return _Law(
        name, chosen, controller, f"Stability conditions of {described}, linearised at rest.",
        f"Stability conditions of {described.split(',')[0]}", "any " + ", ".join(p.name for p in chosen.parameters),
        f"pendulum.{controller.__name__}'s defaults",
    )  # fmt: skip


_LABELS = {
    "a1": "a1 > 0",
    "a2": "a2 > 0",
    "a3": "a3 > 0",
    "a4": "a4 > 0",
    "Delta2": "Delta2 > 0",
    "Delta3": "Delta3 > 0",
}


_CONCLUSION = (
    "the hanging equilibrium is unstable for every k1 > 0, and k1 > 0 is one of the upright "
    "conditions, so the admissible gains (up stable, down unstable) are exactly the gains that "
    "satisfy the upright conditions."
)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "conditions",
        help="exact Routh-Hurwitz and Descartes conditions of the up and down equilibria",
        description="Print the characteristic polynomials of the linearised closed loop at theta = 0 and "
        "theta = pi, their Descartes sign patterns and the Routh-Hurwitz conditions reduced to bounds on "
        "the gains, as emitted by derive/.  --params substitutes a plant (unspecified values: the paper's, "
        "beta = 1e-4, J = m l^2/3); --gains also evaluates each condition and prints the eigenvalues.  "
        "--plant furuta prints those of the Furuta analogue of law (9) (pendulum.FurutaUnified).",
    )
    parser.add_argument(
        "--plant",
        default="cartpole",
        help="the plant, and with it the law: cartpole (law (9), the default) or furuta (pendulum.FurutaUnified)",
    )
    parser.add_argument("--equilibrium", choices=("up", "down", "both"), default="both")
    parser.add_argument(
        "--form",
        choices=("general", "paper"),
        default="general",
        help="general: any J and beta (default); paper: beta = 0, c = 0, J = m l^2/3 as in eq. (11) "
        "(the cart-pole only)",
    )
    parser.add_argument("--params", default=None, help="plant, e.g. M=1,m=1,l=0.3,g=9.81 (default: symbolic)")
    parser.add_argument("--gains", default=None, help="gains to evaluate, e.g. k1=2,k2=140,k3=6,k4=60")
    parser.add_argument("--format", choices=("text", "latex", "json"), default="text")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import sympy

    from pendulum.generated.conditions import CONDITIONS, SYMBOLS

    law = _law(args.plant)
    if args.form not in CONDITIONS[law.name]:
        raise InputError(
            f"--form {args.form}: the {law.plant.name!r} plant's conditions are emitted in the form(s) "
            f"{', '.join(CONDITIONS[law.name])} only (the paper's simplifications are the cart-pole's)"
        )
    symbols = {name: sympy.Symbol(name) for name in SYMBOLS[law.name]}
    given = parse_assignments(args.params, law.param_names, "--params") if args.params is not None else None
    gains = parse_assignments(args.gains, law.linear_gains, "--gains") if args.gains is not None else None
    params = _plant(law, args.form, given, gains)
    subs = (
        {symbols[name]: value for name, value in zip(law.param_names, params.vector(), strict=True)} if params else {}
    )
    which = ("up", "down") if args.equilibrium == "both" else (args.equilibrium,)
    report = {eq: _analyse(CONDITIONS[law.name][args.form][eq], symbols, subs) for eq in which}
    if gains is not None:
        controller = law.controller(**gains)
        for eq in which:
            gain_subs = {symbols[k]: getattr(controller, k) for k in law.linear_gains}
            _evaluate(report[eq], eq, gain_subs, params, controller, law)
    render = {"text": _text, "latex": _latex, "json": _json}[args.format]
    print(render(report, args.form, params, gains, law))
    return 0


def _plant(law: _Law, form: str, given: dict | None, gains: dict | None):
    """The plant's Params to substitute, or None to stay symbolic."""
    if given is None and gains is None:
        return None
    given = dict(given or {})
    if form == "paper":
        if {"beta", "J"} & set(given):
            raise InputError("--params: --form paper fixes beta = 0 and J = m l^2/3; drop them or use --form general")
        given["beta"] = 0.0
    return law.plant.Params(**given)


def _analyse(emitted: dict, symbols: dict, subs: dict) -> dict:
    """SymPy objects for one equilibrium: coefficients, conditions, bounds, Descartes pattern."""
    import sympy

    def parse(text: str):
        expr = sympy.sympify(text, locals=symbols)
        return expr.subs(subs) if subs else expr

    coeffs = [parse(t) for t in emitted["charpoly"]]
    hurwitz = {name: parse(t) for name, t in emitted["hurwitz"].items()}
    explicit = {name: _factored(parse(t)) for name, t in emitted["explicit"].items()}
    pattern = [sympy.sympify(sign + "1", locals=symbols) * parse(decider) for sign, decider in emitted["descartes"]]
    report = {"coeffs": coeffs, "hurwitz": hurwitz, "explicit": explicit, "descartes": pattern}
    if emitted.get("delta3_bound"):  # Delta3 > 0 as a lower bound on one gain (k2), as derive/ reduced it
        gain, terms = emitted["delta3_bound"]
        report["delta3_bound"] = (gain, [(parse(num), parse(den)) for num, den in terms])
    return report


def _fraction_text(pair: tuple, render) -> str:
    numerator, denominator = pair
    if denominator == 1:
        return render(numerator)
    return f"({render(numerator)})/({render(denominator)})"


def _factored(relation):
    """``lhs > rhs`` with rhs factored, when symbolic (``k4 > (J + l**2*m)*(k3 - beta)/(l*m)``)."""
    import sympy

    if isinstance(relation, sympy.core.relational.Relational) and not relation.atoms(sympy.Float):
        factored = sympy.factor(relation.rhs)
        if len(str(factored)) < len(str(relation.rhs)):
            return relation.func(relation.lhs, factored)
    return relation


def _evaluate(report: dict, which: str, gain_subs: dict, params, controller, law: _Law) -> None:
    import pendulum

    values = {name: float(expr.subs(gain_subs)) for name, expr in report["hurwitz"].items()}
    coeffs = pendulum.charpoly(which, params=params, controller=controller)
    eig = pendulum.eigenvalues(which, params=params, controller=controller)
    verdict = pendulum.hurwitz(coeffs)
    report["evaluation"] = {
        "values": values,
        "holds": {name: value > 0 for name, value in values.items()},
        "coefficients": [float(c) for c in coeffs],
        "signs": ["+" if c > 0 else "-" if c < 0 else "0" for c in coeffs],
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "stable": bool(verdict.stable),
        "unstable": bool(verdict.unstable),
    }
    if which == "up":
        report["evaluation"]["admissible"] = bool(pendulum.is_admissible(params=params, controller=controller))
        report["evaluation"]["intervals"] = {
            gain: _containing(
                pendulum.admissible_intervals(gain, params=params, controller=controller), getattr(controller, gain)
            )
            for gain in law.linear_gains
        }


def _containing(intervals: tuple, value: float):
    for lo, hi in intervals:
        if lo < value < hi:
            return [lo, hi]
    return None


def _short(expr) -> str:
    import sympy

    return sympy.sstr(sympy.N(expr, 6) if expr.atoms(sympy.Float) else expr, full_prec=False)


def _k1_statement(pattern_last) -> str | None:
    """What the sign of a4 alone proves, when it is the sign of +-k1."""
    import sympy

    k1 = sympy.Symbol("k1")
    if sympy.simplify(pattern_last + k1) == 0:
        return (
            "a4 has the sign of -k1: for every k1 > 0, p(0) = a4 < 0 < p(+inf), an odd number of sign "
            "changes (Descartes), so p has a real root s > 0 and this equilibrium is unstable whatever "
            "k2, k3, k4 are."
        )
    if sympy.simplify(pattern_last - k1) == 0:
        return "a4 has the sign of k1: k1 > 0 is necessary; for k1 < 0, p(0) < 0 gives a real root s > 0."
    return None


def _follows(report: dict) -> bool:
    """Whether :data:`_CONCLUSION` holds: a4 has the sign of k1 upright and of -k1 hanging."""
    import sympy

    if set(report) != {"up", "down"}:
        return False
    k1 = sympy.Symbol("k1")
    return (
        sympy.simplify(report["up"]["descartes"][-1] - k1) == 0
        and sympy.simplify(report["down"]["descartes"][-1] + k1) == 0
    )


def _text(report: dict, form: str, params, gains, law: _Law) -> str:
    unused = " and ".join(g for g in EMITTED_CONTROLLERS[law.name]["gains"] if g not in law.linear_gains)
    lines = [
        law.title,
        f"form: {form} ({law.general if form == 'general' else 'beta = 0, c = 0, J = m l^2/3'}); "
        f"{unused} do not enter the linearisation at rest.",
        f"plant: {_plant_text(params, law)}",
    ]
    if gains is not None:
        lines.append("gains: " + ", ".join(f"{k}={v:g}" for k, v in gains.items()) + f" (others: {law.others})")
    for which, rep in report.items():
        evaluation = rep.get("evaluation")
        lines += ["", f"== {law.where(which)}", "characteristic polynomial p(s) = s^4 + a1 s^3 + a2 s^2 + a3 s + a4:"]
        lines += [f"  a{i} = {_short(c)}" for i, c in enumerate(rep["coeffs"][1:], start=1)]
        pattern = ", ".join("+" if p == 1 else f"sign({_short(p)})" for p in rep["descartes"])
        lines.append(f"Descartes sign pattern (s^4 ... s^0): [{pattern}]")
        if evaluation:
            lines.append(f"  at these gains: [{', '.join(evaluation['signs'])}]")
        statement = _k1_statement(rep["descartes"][-1])
        if statement:
            lines.append(f"  {statement}")
        lines.append("Routh-Hurwitz: locally asymptotically stable if and only if all of")
        for name, relation in rep["explicit"].items():
            text = _short(relation) if name in ("a1", "a2", "a3", "a4") else f"{_short(rep['hurwitz'][name])} > 0"
            if name == "Delta3" and which == "up" and "delta3_bound" in rep:
                gain, terms = rep["delta3_bound"]
                bound = " + ".join(_fraction_text(t, _short) for t in terms)
                text = f"a2 > a3/a1 + a1 a4/a3 (given a1, a3 > 0), i.e. {gain} > {bound}"
            line = f"  {_LABELS[name]:<11} <=>  {text}"
            if name == "Delta2":
                line += "   [implied by the others: Delta3 = a3 Delta2 - a1^2 a4]"
            if evaluation:
                value = evaluation["values"][name]
                line += f"   [{value:.6g}: {'holds' if value > 0 else 'fails'}]"
            lines.append(line)
        lines.append("  (Delta4 = a4 Delta3 adds nothing; Lienard-Chipart: a1, a3, a4 > 0 and Delta3 > 0 suffice.)")
        if evaluation:
            lines.append("eigenvalues of the linearisation:")
            lines += [f"  {re:+.6f} {im:+.6f}j" for re, im in evaluation["eigenvalues"]]
            state = "stable" if evaluation["stable"] else "unstable" if evaluation["unstable"] else "on the boundary"
            lines.append(f"verdict: {state}")
            if which == "up":
                lines.append(f"admissible (up stable and down unstable): {'yes' if evaluation['admissible'] else 'no'}")
                for gain, interval in evaluation["intervals"].items():
                    if interval:
                        lines.append(f"  {gain} alone may range over ({interval[0]:.6g}, {interval[1]:.6g})")
    if _follows(report):
        lines += ["", "What follows: " + _CONCLUSION]
    return "\n".join(lines)


def _latex_evaluation(evaluation: dict) -> list[str]:
    """A table of the conditions' values at the given gains, and the eigenvalues."""
    names = {"Delta2": r"$\Delta_2$", "Delta3": r"$\Delta_3$"}
    rows = [
        rf"{names.get(k, f'$a_{k[1]}$')} & ${v:.6g}$ & {'holds' if v > 0 else 'fails'} \\"
        for k, v in evaluation["values"].items()
    ]
    eig = ", ".join(f"${re:.6g} {'+' if im >= 0 else '-'} {abs(im):.6g}i$" for re, im in evaluation["eigenvalues"])
    state = "stable" if evaluation["stable"] else "unstable" if evaluation["unstable"] else "on the boundary"
    return [
        r"\par At the given gains:",
        r"\begin{center}",
        r"\begin{tabular}{lrl}",
        r"condition & value & verdict \\ \hline",
        *rows,
        r"\end{tabular}",
        r"\end{center}",
        rf"Eigenvalues: {eig}; verdict: {state}.",
    ]


def _latex_text(text: str) -> str:
    """A plain-text statement with its formulas set in math mode."""
    text = text.replace("p(0) = a4 < 0 < p(+inf)", r"$p(0) = a_4 < 0 < p(+\infty)$").replace("p(0) < 0", "$p(0) < 0$")
    text = text.replace("-k1", "$-k_1$")
    return re.sub(
        r"\b(k1 > 0|k1 < 0|s > 0|a4|k1|k2|k3|k4)(?![^$]*\$ )",
        lambda m: "$" + re.sub(r"([ak])(\d)", r"\1_\2", m.group(0)) + "$",
        text,
    )


def _plant_text(params, law: _Law) -> str:
    if params is None:
        return f"symbolic ({', '.join(law.param_names)})"
    return ", ".join(f"{name}={value:g}" for name, value in zip(law.param_names, params.vector(), strict=True))


def _latex_plant(params, law: _Law) -> str:
    """The plant in LaTeX: the cart-pole's as it always was, another plant's names in math mode (``m_{p}``)."""
    import sympy

    if law.plant.name == "cartpole":
        return _plant_text(params, law).replace("beta", r"$\beta$")
    names = [sympy.latex(sympy.Symbol(name)) for name in law.param_names]
    if params is None:
        return f"symbolic ({', '.join(f'${name}$' for name in names)})"
    return ", ".join(f"${name} = {value:g}$" for name, value in zip(names, params.vector(), strict=True))


def _json(report: dict, form: str, params, gains, law: _Law) -> str:
    out = {}
    for which, rep in report.items():
        out[which] = {
            "charpoly": [str(c) for c in rep["coeffs"]],
            "hurwitz": [str(expr) for expr in rep["hurwitz"].values()],
            "descartes": [str(p) for p in rep["descartes"]],
        }
        if "evaluation" in rep:
            out[which]["evaluation"] = rep["evaluation"]
    return json.dumps(out, indent=2)


def _latex(report: dict, form: str, params, gains, law: _Law) -> str:
    import sympy

    def tex(expr) -> str:
        return sympy.latex(sympy.N(expr, 6) if expr.atoms(sympy.Float) else expr)

    body = [
        r"\documentclass{article}",
        r"\usepackage{amsmath}",
        r"\allowdisplaybreaks",
        r"\begin{document}",
        rf"\section*{{{law.heading}}}",
        f"Form: {form}. Plant: {_latex_plant(params, law)}.",
    ]
    for which, rep in report.items():
        theta = "0" if which == "up" else r"\pi"
        body.append(rf"\subsection*{{{'Upright' if which == 'up' else 'Hanging'} equilibrium ($\theta = {theta}$)}}")
        body.append(r"$p(s) = s^4 + a_1 s^3 + a_2 s^2 + a_3 s + a_4$ with")
        body.append(r"\begin{align*}")
        body.append(r" \\ ".join(rf"a_{i} &= {tex(c)}" for i, c in enumerate(rep["coeffs"][1:], start=1)))
        body.append(r"\end{align*}")
        signs = ", ".join("+" if p == 1 else rf"\operatorname{{sign}}\left({tex(p)}\right)" for p in rep["descartes"])
        body.append(rf"Descartes sign pattern: $\left[{signs}\right]$.")
        body.append(r"Routh--Hurwitz: locally asymptotically stable if and only if")
        body.append(r"\begin{align*}")
        rows = []
        for name, relation in rep["explicit"].items():
            lhs = {"Delta2": r"\Delta_2", "Delta3": r"\Delta_3"}.get(name, f"a_{name[1]}")
            rhs = tex(relation) if name.startswith("a") else rf"{tex(rep['hurwitz'][name])} > 0"
            if name == "Delta3" and which == "up" and "delta3_bound" in rep:
                gain, terms = rep["delta3_bound"]
                bound = " + ".join(tex(n) if d == 1 else rf"\frac{{{tex(n)}}}{{{tex(d)}}}" for n, d in terms)
                rhs = (
                    r"a_2 > \frac{a_3}{a_1} + \frac{a_1 a_4}{a_3} \text{ (given $a_1, a_3 > 0$)} \\ \iff{}& "
                    rf"{sympy.latex(sympy.Symbol(gain))} > {bound}"
                )
            rows.append(rf"{lhs} > 0 \iff{{}}& {rhs}")
        body.append(r" \\ ".join(rows))
        body.append(r"\end{align*}")
        body.append(
            r"$\Delta_2 > 0$ is implied by the others ($\Delta_3 = a_3 \Delta_2 - a_1^2 a_4$), and "
            r"$\Delta_4 = a_4 \Delta_3$ adds nothing."
        )
        statement = _k1_statement(rep["descartes"][-1])
        if statement:
            body.append(r"\par " + _latex_text(statement))
        if "evaluation" in rep:
            body += _latex_evaluation(rep["evaluation"])
    if _follows(report):
        body.append(r"\paragraph{What follows.} " + _latex_text(_CONCLUSION))
    body.append(r"\end{document}")
    return "\n".join(body)
