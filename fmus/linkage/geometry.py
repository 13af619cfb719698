"""Reference configuration and closed-form kinematics of the ideal mechanism.

Plane frame: BH2 (pivot J3 of the auxiliary lever arm) at the origin, the shaft
axis O4 on the +x axis.  At the reference position both the lever output arm
(J3 -> J2) and the lever arm (O4 -> J4) point along +y, the auxiliary rod joins
J2 and J4 and the input arm J3 -> J1 is turned `arm_angle` clockwise from the
output arm; the EMA axis (BH1 -> J1) is perpendicular to the input arm there, so
that pushing the rod out turns the levers counter-clockwise (positive shaft
angle).  With the sheet's parallelogram (b = c, ground = rod length) the shaft
angle equals the auxiliary-lever angle and the transmission arm ds/dtheta at the
reference equals the input arm a = 114.4 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Geometry:
    a: float  # input arm J3-J1
    b: float  # output arm J3-J2
    gamma: float  # angle output arm -> input arm (clockwise)
    c: float  # lever arm O4-J4
    rod_len: float  # auxiliary rod J2-J4
    act_len: float  # actuating rod length
    d0: float  # BH1 -> J1 at the reference
    phi0: float
    theta0: float
    psi0: float
    p1: tuple[float, float]  # BH1
    o4: tuple[float, float]  # shaft axis

    def j1_ref(self):
        return (self.a * math.cos(self.phi0 - self.gamma), self.a * math.sin(self.phi0 - self.gamma))


def make_geometry(p: dict) -> Geometry:
    a, b, c = p["aux_lever.input_arm"], p["aux_lever.output_arm"], p["lever.arm"]
    gamma = p["aux_lever.arm_angle"]
    L = p["aux_rod.length"]
    if L <= abs(c - b):
        raise ValueError("aux_rod.length must exceed |lever.arm - aux_lever.output_arm|")
    d0 = p["ema.mount_distance"]
    phi0 = theta0 = math.pi / 2
    alpha0 = phi0 - gamma
    psi0 = alpha0 + math.pi / 2
    j1 = (a * math.cos(alpha0), a * math.sin(alpha0))
    p1 = (j1[0] - d0 * math.cos(psi0), j1[1] - d0 * math.sin(psi0))
    o4 = (math.sqrt(L * L - (c - b) ** 2), 0.0)
    return Geometry(a, b, gamma, c, L, p["rod.length"], d0, phi0, theta0, psi0, p1, o4)


def lever_angle_from_rod(g: Geometry, s: float) -> float:
    """Absolute auxiliary-lever angle phi for rod displacement s (ideal joints)."""
    D = math.hypot(*g.p1)
    kappa = math.atan2(g.p1[1], g.p1[0])
    cosv = (g.a**2 + D**2 - (g.d0 + s) ** 2) / (2 * g.a * D)
    v = math.acos(max(-1.0, min(1.0, cosv)))
    alpha0 = g.phi0 - g.gamma
    # branch: the one containing the reference configuration
    cands = [kappa + v, kappa - v]
    alpha = min(cands, key=lambda x: abs(math.remainder(x - alpha0, 2 * math.pi)))
    return alpha + g.gamma


def shaft_angle_from_lever(g: Geometry, phi: float) -> float:
    """Absolute shaft angle theta of the four-bar for lever angle phi (ideal joints)."""
    j2 = (g.b * math.cos(phi), g.b * math.sin(phi))
    dx, dy = j2[0] - g.o4[0], j2[1] - g.o4[1]
    r = math.hypot(dx, dy)
    base = math.atan2(dy, dx)
    cosv = (g.c**2 + r**2 - g.rod_len**2) / (2 * g.c * r)
    v = math.acos(max(-1.0, min(1.0, cosv)))
    cands = [base + v, base - v]
    return min(cands, key=lambda x: abs(math.remainder(x - g.theta0, 2 * math.pi)))


def shaft_angle_from_rod(g: Geometry, s: float) -> float:
    """Shaft angle relative to the reference (the FMU output) for rod displacement s."""
    return shaft_angle_from_lever(g, lever_angle_from_rod(g, s)) - g.theta0


def transmission_arm(g: Geometry, s: float, ds: float = 1e-6) -> float:
    """ds/dtheta [m/rad] at rod displacement s (the local arm: rod force = torque / arm)."""
    return 2 * ds / (shaft_angle_from_rod(g, s + ds) - shaft_angle_from_rod(g, s - ds))
