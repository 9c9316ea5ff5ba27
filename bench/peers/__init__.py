"""Independent peers of :mod:`pendulum`'s integrators, one module each, for the speed benchmarks.

Every module writes its own right-hand side of eqs. (1)-(2) under law (9)
(state ``[x, theta, xdot, thetadot]``, theta = 0 upright) from the numbers in
:mod:`bench.peers._case`, imports nothing from :mod:`pendulum`, and has
``available() -> str | None``: ``None`` when its packages import, otherwise
the reason it cannot run (the benchmarks then say so and run the rest).
Install the peers with ``pip install -e ".[bench]"``.

- :mod:`bench.peers.scipy_peers`: SciPy ``solve_ivp`` (LSODA, DOP853, RK45), plain Python RHS;
- :mod:`bench.peers.numbalsoda_peer`: numbalsoda's LSODA on a numba ``cfunc`` RHS;
- :mod:`bench.peers.numba_peer`: fixed-step RK4 in numba, one run and a ``prange`` batch;
- :mod:`bench.peers.diffrax_peer`: diffrax Tsit5 and Dopri8 with a PID step-size controller, jitted, and a vmap batch.
"""

PEERS = ("scipy_peers", "numbalsoda_peer", "numba_peer", "diffrax_peer")
