"""Symbolic derivation of the cart-pole model of Papadopoulos & Alexandridis.

Everything in this package is SymPy and runs only at development time:
``python -m derive`` (``make derive``) writes the CasADi source in ``generated/``
that the runtime package ``pendulum`` imports.  Nothing here is imported by
``pendulum``.

Modules, in pipeline order:

- :mod:`derive.symbols`   -- the paper's symbols and the fixed argument orders.
- :mod:`derive.model`     -- Lagrangian, eqs. (1)-(3), state space (4), energy.
- :mod:`derive.control`   -- laws (7) and (9), closed loop, equilibria, eq. (11).
- :mod:`derive.stability` -- characteristic polynomials, Routh-Hurwitz, Descartes.
- :mod:`derive.proofs`    -- the symbolic identities the paper states, as checks.
- :mod:`derive.printer`   -- a SymPy printer that writes ``casadi`` calls.
- :mod:`derive.emit`      -- writes ``generated/``.
"""
