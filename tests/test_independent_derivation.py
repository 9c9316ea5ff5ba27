"""derive/'s model against an independent derivation with sympy.physics.mechanics."""

import sympy as sp
from sympy.physics import mechanics as me

from derive import model
from derive.symbols import F, J, M, beta, g, l, m, theta, thetadot, x, xdot


def mechanics_model():
    """Cart (particle) + rod (rigid body about its centre of mass), LagrangesMethod."""
    q1, q2 = me.dynamicsymbols("q1 q2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    N = me.ReferenceFrame("N")  # N.y points up
    O = me.Point("O")
    O.set_vel(N, 0)
    cart_point = O.locatenew("C", q1 * N.x)
    cart_point.set_vel(N, q1d * N.x)
    rod_frame = N.orientnew("B", "Axis", [-q2, N.z])  # theta measured clockwise from up
    centre = cart_point.locatenew("G", l * sp.sin(q2) * N.x + l * sp.cos(q2) * N.y)
    centre.set_vel(N, centre.pos_from(O).dt(N))
    cart = me.Particle("cart", cart_point, M)
    rod = me.RigidBody("rod", centre, rod_frame, m, (me.inertia(rod_frame, 0, 0, J), centre))
    rod.potential_energy = m * g * centre.pos_from(O).dot(N.y)
    lagrangian = me.Lagrangian(N, cart, rod)
    forces = [(cart_point, (F - beta * q1d) * N.x)]
    method = me.LagrangesMethod(lagrangian, [q1, q2], forcelist=forces, frame=N)
    method.form_lagranges_equations()
    to_symbols = {q1d: xdot, q2d: thetadot}
    mass = method.mass_matrix.subs(to_symbols).subs({q1: x, q2: theta})
    forcing = method.forcing.subs(to_symbols).subs({q1: x, q2: theta})
    return mass, forcing


def test_mass_matrix_equals_D():
    mass, _ = mechanics_model()
    assert sp.simplify(mass - model.matrix_form()["D"]) == sp.zeros(2, 2)


def test_accelerations_equal_an_independent_lagrangian_derivation():
    mass, forcing = mechanics_model()
    independent = mass.LUsolve(forcing)
    derived = model.accelerations()
    for i in range(2):
        assert model.trig_cancel(independent[i] - derived[i]) == 0


def test_accelerations_equal_newtons_laws_by_hand():
    # Newton: cart  M xdd = F - beta xdot - H;  rod  m (xdd + l(cos thdd - sin thd^2)) = H,
    # m(-l sin thdd - l cos thd^2) = V - m g,  J thdd = V l sin - H l cos (torque about G).
    xdd, thdd, H, V = sp.symbols("xdd thdd H V")
    s, c = sp.sin(theta), sp.cos(theta)
    equations = [
        M * xdd - (F - beta * xdot - H),
        m * (xdd + l * (c * thdd - s * thetadot**2)) - H,
        m * (-l * (s * thdd + c * thetadot**2)) - (V - m * g),
        J * thdd - (V * l * s - H * l * c),
    ]
    solution = sp.solve(equations, [xdd, thdd, H, V], dict=True)[0]
    derived = model.accelerations()
    assert model.trig_cancel(solution[xdd] - derived[0]) == 0
    assert model.trig_cancel(solution[thdd] - derived[1]) == 0
