"""Symbolic derivation of the cart-pole model of Papadopoulos & Alexandridis.

Everything in this package is SymPy and runs only at development time:
``python -m derive`` (``make derive``) writes the CasADi source in ``generated/``
that the runtime package ``pendulum`` imports.  Nothing here is imported by
``pendulum``.

Modules, in pipeline order:

- :mod:`derive.symbols`   -- the plant symbols and the fixed argument orders.
- :mod:`derive.model`     -- the plant as T, V, Rayleigh R and input; eqs. (1)-(4), energy.
- :mod:`derive.controllers` -- each control law as a separate specification (law (9), its gains).
- :mod:`derive.closed_loop` -- a law on the plant: closed loop, equilibria, Jacobians (eqs. (7)-(11)).
- :mod:`derive.stability` -- characteristic polynomials, Routh-Hurwitz, Descartes.
- :mod:`derive.proofs`    -- the symbolic identities the paper states, as checks.
- :mod:`derive.printer`   -- a SymPy printer that writes ``casadi`` calls.
- :mod:`derive.emit`      -- writes ``generated/``.
"""
