"""EMA anchorage: housing mass on a spring-damper to the structure.

x_h = housing displacement (the anchorage deflection), positive outward like the nut.
The PRSM reaction -F_prsm acts on the housing:  m_h x_h'' = -F_prsm - k_a x_h - c_a x_h'.
"""

from .jit import njit


@njit(cache=True)
def anchorage_force(x_h, v_h, stiffness, damping):
    """Force of the anchorage on the housing [N] (restoring, towards x_h = 0)."""
    return -stiffness * x_h - damping * v_h
