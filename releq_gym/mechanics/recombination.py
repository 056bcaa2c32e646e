"""Input recombination: a basis of span{f_i} in which Assumption 2 holds, when one exists.

Of the paper's conditions only two depend on the chosen basis of the inputs, not on the span
``span{b_1..b_m}``: the diagonal part of Assumption 2 (``<b_i : b_i> in span{b_j}``) and
Assumption 3. With ``m = n - 1`` (Assumption 5) and Assumption 1, Assumption 3 holds in every
basis (Remark 9), so only the diagonal condition is left. Modulo span B the map
``c -> <B c : B c>`` is then one real quadratic form ``S`` on ``R^m`` (``S_kl = l(<b_k : b_l>)`` for
a linear form ``l`` vanishing on span B), and the condition asks for a basis of ``R^m`` made of
isotropic vectors of ``S`` (``c^T S c = 0``). Such a basis exists iff ``S`` is zero or indefinite;
it is built from the eigenvectors of ``S``: pairs ``sqrt|l_q| v_p +- sqrt(l_p) v_q`` of a positive
and a negative eigenvalue, each other eigenvector combined with one of them, kernel vectors as
they are.

Example: a satellite whose two thrusters are rotated by an angle ``a`` in the plane of the
principal axes ``e1, e2`` (``f_1 = (cos a, sin a, 0)``, ``f_2 = (-sin a, cos a, 0)``) fails
Assumption 2, since ``<b_1 : b_1>`` has a component ``sin 2a (J2 - J1)/(J1 J2 J3) e3``. Here
``S`` is indefinite and its isotropic directions are the principal axes, so
:func:`recombine_inputs` returns the satellite with thrusters about ``e1`` and ``e2`` (up to
order and sign) and ``T`` with ``u = T u'``, the rotation by ``-a`` (up to the same).
"""

from __future__ import annotations

import numpy as np

from .system import MechanicalSystem

Array = np.ndarray

__all__ = ["recombine_inputs"]


def recombine_inputs(system: MechanicalSystem) -> tuple[MechanicalSystem, Array]:
    """A new input basis ``f' = F T`` in which Assumption 2 (and 3) hold, and ``T`` (``u = T u'``).

    The force ``F u`` equals ``F' u'`` for ``u = T u'``, so a controller designed for the returned
    system drives the original one with ``u = T u'``. The columns of ``F' = F T`` have unit
    Euclidean norm. A system that already meets Assumption 2 is returned with ``T`` the identity
    only if that basis is isotropic already; otherwise a recombined one is returned.

    Args:
        system: a system meeting the standing assumption and Assumptions 1, 4 and 5, whose
            ``span{b_i, <b_i : b_j>}`` is the whole algebra (the rank part of Assumption 2).

    Returns:
        ``(recombined_system, T)``.

    Raises:
        ValueError: naming the assumption that no recombination can fix (the span-based ones, or
            the rank part of Assumption 2), ``m != n - 1`` (not handled), or a definite form ``S``
            (no input basis meets Assumption 2).

    Accuracy: ``S`` is computed in the given basis, so its rounding errors grow with that basis's
    conditioning (two nearly parallel inputs). When the recombined basis misses Assumption 2's
    tolerance for that reason, one refinement pass recombines it again: its unit, isotropic
    columns are well conditioned, its ``S`` nearly zero on the diagonal, and ``T`` is the product
    of the two passes'.
    """
    recombined, T = _recombine_once(system)
    if not recombined.assumptions().holds("assumption_2", "assumption_3"):
        refined, T2 = _recombine_once(recombined)
        recombined, T = refined, T @ T2
    recombined.require("assumption_2", "assumption_3")
    return recombined, T


def _recombine_once(system: MechanicalSystem) -> tuple[MechanicalSystem, Array]:
    """One pass of :func:`recombine_inputs` (its checks and construction, without its final
    requirement)."""
    report = system.assumptions()
    if not report["assumption_5"].holds:
        raise ValueError(
            f"recombine_inputs handles m = n - 1 inputs (Assumption 5); {system.name} has "
            f"m = {system.m}, n = {system.n}"
        )
    for name in ("standing", "assumption_1", "assumption_4"):
        if not report[name].holds:
            raise ValueError(
                f"{system.name}: {name.replace('_', ' ')} fails and does not depend on the input "
                f"basis (recombination keeps span{{b_i}}): {report[name].explain()}"
            )
    result2 = report["assumption_2"]
    if not result2.holds and result2.product.startswith("rank"):
        raise ValueError(
            f"{system.name}: assumption 2 fails in its rank part, which no input basis changes: "
            f"{result2.explain()}"
        )
    scale = system.scale
    B = system.B
    norms = np.array([scale.norm(B[:, i]) for i in range(system.m)])
    Bn = B / norms  # unit kinetic-energy norm
    Y = scale.L.T @ Bn
    U, _, _ = np.linalg.svd(Y, full_matrices=True)
    normal = U[:, -1]  # I-orthonormal coordinates: the unit normal of span B
    m = system.m
    S = np.empty((m, m))
    for k in range(m):
        for j in range(k, m):
            value = normal @ (scale.L.T @ system.symmetric_product(Bn[:, k], Bn[:, j]))
            S[k, j] = S[j, k] = value / scale.K
    eigenvalues, V = np.linalg.eigh(S)
    zero = scale.zero_tolerance(system.tol)
    positive = [i for i in range(m) if eigenvalues[i] > zero]
    negative = [i for i in range(m) if eigenvalues[i] < -zero]
    if (positive and not negative) or (negative and not positive):
        raise ValueError(
            f"{system.name}: no input basis meets assumption 2: c -> <B c : B c> modulo "
            f"span{{b_i}} is a definite form (eigenvalues relative to the scale "
            f"{np.round(eigenvalues, 12).tolist()}), so every input has <b : b> off span{{b_i}}"
        )
    W = np.empty((m, m))
    if positive:
        p, q = positive[-1], negative[0]
        lp, lq = eigenvalues[p], -eigenvalues[q]
        for k in range(m):
            if k == p:
                W[:, k] = np.sqrt(lq) * V[:, p] + np.sqrt(lp) * V[:, q]
            elif k == q:
                W[:, k] = np.sqrt(lq) * V[:, p] - np.sqrt(lp) * V[:, q]
            elif eigenvalues[k] > zero:
                W[:, k] = np.sqrt(lq) * V[:, k] + np.sqrt(eigenvalues[k]) * V[:, q]
            elif eigenvalues[k] < -zero:
                W[:, k] = np.sqrt(lp) * V[:, k] + np.sqrt(-eigenvalues[k]) * V[:, p]
            else:
                W[:, k] = V[:, k]
    else:
        W = V.copy()
    T = W / norms[:, None]  # B T = Bn W
    forces = system.forces @ T
    column = np.linalg.norm(forces, axis=0)
    T = T / column
    # deterministic sign: the largest entry of each new force is positive
    F_new = system.forces @ T
    signs = np.sign(F_new[np.argmax(np.abs(F_new), axis=0), np.arange(m)])
    T = T * signs
    suffix = " (inputs recombined)"
    recombined = MechanicalSystem(
        system.group,
        system.inertia,
        system.forces @ T,
        system.xi_re,
        name=system.name if system.name.endswith(suffix) else system.name + suffix,
        tol=system.tol,
    )
    return recombined, T
