"""Transcriptions of an optimal-control problem into an NLP of ``casadi.Opti``: one object per transcription.

Each takes the dynamics ``f(state, u, params)``, the number of intervals and the horizon (a decision variable
or a number), adds the decision variables and the defect constraints to an ``Opti``, and returns the nodes: the
states at the interval boundaries (n, N + 1), the input (1, N, constant on each interval) and the states at
every point where the path constraints are imposed.  Adding a transcription is one class and one entry of
:data:`TRANSCRIPTIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["TRANSCRIPTIONS", "Collocation", "MultipleShooting", "Nodes"]


@dataclass(frozen=True)
class Nodes:
    """What a transcription gives the problem: X (n, N + 1), U (1, N), the states (n, m) at its path points, and
    where those are (m,), as fractions of the horizon (for the initial guess)."""

    X: ca.MX
    U: ca.MX
    path: ca.MX
    path_times: np.ndarray


@dataclass(frozen=True)
class Collocation:
    """Orthogonal collocation of ``degree`` points per interval (CasADi's ``collocation_points``), the input
    constant on each interval: on each, the state is the polynomial through its start and the points, with
    ``h f`` equal to its derivative at the points, and it ends where the next interval starts."""

    scheme: str  # "radau" or "legendre"
    degree: int = 3

    @property
    def name(self) -> str:
        return self.scheme

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """C (d + 1, d + 1): the derivative of the basis at the points; D (d + 1,): its value at the interval's end."""
        tau = np.append(0.0, ca.collocation_points(self.degree, self.scheme))
        C, D = np.zeros((self.degree + 1, self.degree + 1)), np.zeros(self.degree + 1)
        for j in range(self.degree + 1):
            basis = np.poly1d([1.0])
            for r in range(self.degree + 1):
                if r != j:
                    basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            D[j] = basis(1.0)
            derivative = np.polyder(basis)
            for r in range(self.degree + 1):
                C[j, r] = derivative(tau[r])
        return C, D

    def transcribe(self, opti: ca.Opti, f: ca.Function, n: int, intervals: int, horizon, params) -> Nodes:
        C, D = self.coefficients()
        h = horizon / intervals
        X, U = opti.variable(n, intervals + 1), opti.variable(1, intervals)
        Z = opti.variable(n, intervals * self.degree)  # the collocation states, interval by interval
        for k in range(intervals):
            points = [X[:, k]] + [Z[:, k * self.degree + j] for j in range(self.degree)]
            for j in range(1, self.degree + 1):
                slope = sum(C[r, j] * points[r] for r in range(self.degree + 1))
                opti.subject_to(h * f(points[j], U[:, k], params) == slope)
            opti.subject_to(X[:, k + 1] == sum(D[r] * points[r] for r in range(self.degree + 1)))
        tau = np.asarray(ca.collocation_points(self.degree, self.scheme))
        where = np.concatenate([np.arange(intervals + 1), (np.arange(intervals)[:, None] + tau[None, :]).ravel()])
        return Nodes(X, U, ca.horzcat(X, Z), where / intervals)


@dataclass(frozen=True)
class MultipleShooting:
    """Multiple shooting with ``substeps`` classical RK4 steps per interval, the input constant on each."""

    substeps: int = 4

    @property
    def name(self) -> str:
        return "multiple-shooting"

    def transcribe(self, opti: ca.Opti, f: ca.Function, n: int, intervals: int, horizon, params) -> Nodes:
        h = horizon / intervals / self.substeps
        X, U = opti.variable(n, intervals + 1), opti.variable(1, intervals)
        for k in range(intervals):
            x, u = X[:, k], U[:, k]
            for _ in range(self.substeps):
                k1 = f(x, u, params)
                k2 = f(x + h / 2 * k1, u, params)
                k3 = f(x + h / 2 * k2, u, params)
                k4 = f(x + h * k3, u, params)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            opti.subject_to(X[:, k + 1] == x)
        return Nodes(X, U, X, np.arange(intervals + 1) / intervals)


#: Every transcription, by the name ``transcription=`` takes.
TRANSCRIPTIONS = {t.name: t for t in (Collocation("radau"), Collocation("legendre"), MultipleShooting())}
