"""The coefficients of sinCosRayAngle (modules/omni/src/epipolar_residual.hpp): polynomials of degree 8 in v = u^2,
u = theta - pi/2 in [-pi/2, pi/2], for cos u and sin(u) / u, fitted on [0, (pi/2)^2].

Each is a least-squares fit on 400 Chebyshev nodes (close to the minimax fit for these smooth functions), with its
coefficients rounded to doubles one at a time from the lowest degree up, the higher ones refitted to what the rounded
ones leave: the fit of exact coefficients, rounded afterwards, was off by up to 4.3e-16 in double arithmetic (the
rounding of its coefficients near 1/2 and 1/24), these by 3.9e-16, against 3.9e-16 for the Taylor series to u^20
and u^21 that they replaced. Needs mpmath (pip install mpmath); prints the C++ arrays and the error of the rounded
coefficients in exact arithmetic.

    python3 scripts/fit_ray_angle_sincos.py
"""

import mpmath as mp

mp.mp.dps = 60
HI = (mp.pi / 2) ** 2
NODES = [HI * (1 - mp.cos(mp.pi * (i + mp.mpf(1) / 2) / 400)) / 2 for i in range(400)]


def fit_rest(f, degree, fixed):
    """Least squares of f - sum fixed_i v^i by c_k v^k + ... + c_degree v^degree, k = len(fixed)."""
    k = len(fixed)
    A = mp.matrix([[v ** j for j in range(k, degree + 1)] for v in NODES])
    b = mp.matrix([f(v) - sum(c * v ** i for i, c in enumerate(fixed)) for v in NODES])
    x = mp.lu_solve(A.T * A, A.T * b)
    return [x[i] for i in range(degree + 1 - k)]


def rounded_fit(f, degree):
    fixed = []
    for _ in range(degree + 1):
        fixed.append(mp.mpf(float(fit_rest(f, degree, fixed)[0])))
    return fixed


def main():
    functions = (
        ("kc", lambda v: mp.cos(mp.sqrt(v)), lambda v: 1),  # cos u
        ("ks", lambda v: mp.sin(mp.sqrt(v)) / mp.sqrt(v) if v else mp.mpf(1), lambda v: mp.sqrt(v)),  # sin(u) / u
    )
    grid = mp.linspace(mp.mpf(0), HI, 3000)
    for name, f, weight in functions:
        c = rounded_fit(f, 8)
        err = max(abs(f(v) - sum(ci * v ** i for i, ci in enumerate(c))) * weight(v) for v in grid)
        print(f"static const double {name}[9] = {{{', '.join(repr(float(x)) for x in reversed(c))}}};")
        print(f"// max |error| of {'cos u' if name == 'kc' else 'sin u'}: {mp.nstr(err, 3)}")


if __name__ == "__main__":
    main()
