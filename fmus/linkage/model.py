"""The linkage as a stepping model (what the FMU adapter delegates to) and as f(t, x, u).

    m = LinkageModel({"joint1.clearance": 1e-4, "aux_rod.flexible": True})
    m.step(h, nut_velocity, load_torque)   # constant (zero-order hold) inputs over h
    m.outputs(nut_velocity, load_torque)   # dict of the FMU outputs
    s = m.get_state(); m.set_state(s)      # complete state, bit-exact replay

`derivatives(t, x, u)` is the pure right-hand side for a monolithic reference: x is
the continuous state, u = (nut_velocity, load_torque); the contact latches are
discrete states handled by the stepper (`integrator.advance`).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from . import dynamics as D
from . import wear as W
from .beam_modes import reduce_beam
from .compiled import advance_or_keep, evaluate, output_vector, wear_outputs
from .contact_force import effective_modulus
from .geometry import lever_angle_from_rod, make_geometry, shaft_angle_from_lever
from .integrator import M_JAC_AGE, MODE_SIZE, STATS_SIZE
from .parameters import CONTACT_MODELS, resolve

OUTPUT_NAMES = (
    "rod_position", "rod_force", "shaft_angle", "shaft_speed", "shaft_acceleration",
    *[f"joint{j}.{q}" for j in range(1, 5) for q in ("penetration", "contact_force", "eccentricity")],
    *[f"joint{j}.wear.{q}" for j in range(1, 5) for q in ("volume", "depth_max")],
)


class _Outputs(list):
    """The outputs in OUTPUT_NAMES order; the wear figures are computed when one is first read (a
    master that reads none of them pays nothing for them)."""

    def __init__(self, values, model):
        super().__init__(values)
        self._model = model

    def __getitem__(self, i):
        if len(self) < len(OUTPUT_NAMES) and not 0 <= i < len(self):
            self.extend(self._model.wear_outputs_cached())
        return list.__getitem__(self, i)

    def complete(self) -> list:
        self[-1]
        return list(self)


def _circle_meet(c1, r1, c2, r2, near) -> tuple[float, float]:
    """The intersection of two circles nearest `near` (the journal offsets are tiny: it exists)."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    d = math.hypot(dx, dy)
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    mx, my = c1[0] + a * dx / d, c1[1] + a * dy / d
    pts = ((mx - h * dy / d, my + h * dx / d), (mx + h * dy / d, my - h * dx / d))
    return min(pts, key=lambda p: math.hypot(p[0] - near[0], p[1] - near[1]))


class LinkageModel:
    def __init__(self, params: dict | None = None):
        self.p = resolve(params)
        self._build()
        self.reset()

    # --- setup -------------------------------------------------------------
    def _build(self):
        p = self.p
        g = make_geometry(p)
        self.geom = g
        flexible = bool(p["aux_rod.flexible"])
        k = int(p["aux_rod.modes"]) if flexible else 0
        for j in range(1, 5):
            if p[f"joint{j}.clearance"] < 0 or p[f"joint{j}.clearance"] >= p["contact.bearing_radius"]:
                raise ValueError(f"joint{j}.clearance must be in [0, contact.bearing_radius)")
            if not 0.0 <= p[f"joint{j}.initial_eccentricity"] <= 1.0:
                raise ValueError(f"joint{j}.initial_eccentricity must be in [0, 1] (a fraction of the clearance)")
        G = np.zeros(W.block_size(self._wear_nodes()))
        G[D.G_A], G[D.G_B], G[D.G_GAMMA], G[D.G_C] = g.a, g.b, g.gamma, g.c
        G[D.G_L], G[D.G_D0], G[D.G_ACT] = g.rod_len, g.d0, g.act_len
        G[D.G_P1X], G[D.G_P1Y] = g.p1
        G[D.G_O4X], G[D.G_O4Y] = g.o4
        G[D.G_MROD], G[D.G_IROD], G[D.G_IH] = p["rod.mass"], p["rod.inertia"], p["ema.housing_inertia"]
        G[D.G_M3], G[D.G_I3] = p["aux_lever.mass"], p["aux_lever.inertia"]
        G[D.G_ISH] = p["lever.inertia"] + p["shaft.inertia"] + p["disk.inertia"]
        G[D.G_KD], G[D.G_CD] = p["drive.stiffness"], p["drive.damping"]
        G[D.G_TC], G[D.G_KH], G[D.G_TH0] = p["load.constant_torque"], p["load.hinge_stiffness"], g.theta0
        for j in range(4):
            G[D.G_CL1 + j] = p[f"joint{j + 1}.clearance"]
        G[D.G_RB], G[D.G_LB] = p["contact.bearing_radius"], p["contact.bearing_length"]
        G[D.G_ESTAR] = effective_modulus(
            p["contact.bearing_modulus"], p["contact.bearing_poisson"],
            p["contact.journal_modulus"], p["contact.journal_poisson"])
        G[D.G_CR], G[D.G_NEXP] = p["contact.restitution"], p["contact.exponent"]
        G[D.G_FLOOR] = p["contact.onset_velocity_floor"]
        G[D.G_CF], G[D.G_V0], G[D.G_V1] = p["contact.friction_coefficient"], p["contact.v0"], p["contact.v1"]
        G[D.G_MODEL] = CONTACT_MODELS[p["contact.model"]]
        G[D.G_BAUM] = p["solver.baumgarte"]
        G[D.G_ONSET] = p["solver.onset_tolerance"]
        G[D.G_STIFF] = 1.0 if p["solver.stiff_switching"] else 0.0
        grav = float(p["gravity.acceleration"])
        G[D.G_GX], G[D.G_GY] = grav * math.cos(p["gravity.angle"]), grav * math.sin(p["gravity.angle"])
        G[D.G_MH], G[D.G_DH] = p["ema.housing_mass"], p["ema.housing_cg"]
        m_rod, eye = p["aux_rod.mass"], p["aux_rod.eye_mass"]
        beam = reduce_beam(g.rod_len, m_rod, p["aux_rod.modulus"], p["aux_rod.diameter"],
                           p["aux_rod.elements"], k)
        self.beam = beam
        # rigid-motion mass of the two end points: the beam's (isotropic) m_bb plus the eyes
        G[D.G_MAA] = beam.m_bb[1, 1] + eye
        G[D.G_MAB] = beam.m_bb[1, 3]
        G[D.G_MBB] = beam.m_bb[3, 3] + eye
        G[D.G_FLEX] = 1.0 if flexible else 0.0
        zeta = p["aux_rod.modal_damping"]
        G[D.G_ZETA] = zeta
        G[D.G_KAX] = beam.k_axial
        # damping of the stretch: zeta of the two-end-mass axial mode
        m_rel = (G[D.G_MAA] * G[D.G_MBB] - G[D.G_MAB] ** 2) / (G[D.G_MAA] + G[D.G_MBB] + 2 * G[D.G_MAB])
        G[D.G_CAX] = 2 * zeta * math.sqrt(beam.k_axial * m_rel)
        self.G = G
        self._build_wear()
        self.k = k
        self.cb = np.ascontiguousarray(beam.c_b[:, :k])
        self.om = np.ascontiguousarray(beam.omega[:k])
        self.sl = np.ascontiguousarray(beam.slope[:, :k])
        n = 10 + k
        self.n = n
        atol = np.empty(2 * n + 1)
        atol[:n] = p["solver.atol_position"]
        atol[n:2 * n] = p["solver.atol_velocity"]
        atol[2 * n] = p["solver.atol_position"]
        self.atol = atol
        self.rtol = float(p["solver.rtol"])
        self.hmax = float(p["solver.max_step"])

    def _wear_nodes(self) -> int:
        n = self.p["wear.nodes"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 16:
            raise ValueError("wear.nodes must be an integer >= 16")
        return n

    def _build_wear(self):
        """The wear block of G and the starting profiles (wear.py)."""
        p, G = self.p, self.G
        n = self._wear_nodes()
        G[W.G_WNODES] = n
        G[W.G_WSTART] = float(p["wear.start_time"])
        self._prof0 = np.zeros((8, n))
        self.worn = []  # the joints whose contact works on a worn profile (1-based)
        for j in range(1, 5):
            enabled = bool(p[f"joint{j}.wear.enabled"])
            path = str(p[f"joint{j}.wear.profile_file"])
            k, hard, share = (float(p[f"joint{j}.wear.{q}"]) for q in ("coefficient", "hardness", "journal_share"))
            if not enabled and not path:
                continue
            if p[f"joint{j}.clearance"] <= 0.0:
                raise ValueError(f"joint{j}.wear: wear needs a clearance joint (joint{j}.clearance > 0)")
            if k < 0.0 or hard <= 0.0 or not 0.0 <= share <= 1.0:
                raise ValueError(f"joint{j}.wear: coefficient must be >= 0, hardness > 0, journal_share in [0, 1]")
            if path:
                self._prof0[2 * j - 2], self._prof0[2 * j - 1] = W.read_profile(
                    path, n, f"joint{j}.wear.profile_file")
            G[W.G_WGEO + j - 1] = 1.0
            G[W.G_WSHARE + j - 1] = share
            if enabled and k > 0.0:
                G[W.G_WRATE + j - 1] = k / hard
                G[W.G_WEVOLVE] = 1.0
            self.worn.append(j)
        self.profiles = W.profiles_view(G)  # a view: the integrator writes into G
        self._wear_buf = np.zeros(8)
        self._set_profiles(self._prof0)

    def _set_profiles(self, profiles):
        self.profiles[:] = profiles
        W.set_read_flags(self.G)
        self._wear_out = None

    def wear_outputs(self) -> list[float]:
        """Per joint the wear volume [m3] and the largest clearance increase [m] (OUTPUT_NAMES order)."""
        wear_outputs(self.G, self._wear_buf)
        return self._wear_buf.tolist()

    def write_profiles(self) -> list[str]:
        """Write each worn joint's profile to its jointN.wear.profile_output (if set); the paths."""
        done = []
        for j in self.worn:
            path = str(self.p[f"joint{j}.wear.profile_output"])
            if path:
                W.write_profile(path, self.profiles[2 * j - 2], self.profiles[2 * j - 1],
                                f"joint{j} worn profile at t = {self.t!r} s")
                done.append(path)
        return done

    def ideal_configuration(self, s: float) -> np.ndarray:
        """Coordinates q of the ideal mechanism (journals centred) at rod displacement s."""
        g = self.geom
        phi = lever_angle_from_rod(g, s)
        th = shaft_angle_from_lever(g, phi)
        j1 = (g.a * math.cos(phi - g.gamma), g.a * math.sin(phi - g.gamma))
        psi = math.atan2(j1[1] - g.p1[1], j1[0] - g.p1[0])
        ext = math.hypot(j1[0] - g.p1[0], j1[1] - g.p1[1])
        q = np.zeros(self.n)
        q[D.PSI], q[D.S] = psi, ext - g.d0
        q[D.PHI] = phi
        q[D.XA], q[D.YA] = g.b * math.cos(phi), g.b * math.sin(phi)
        q[D.XB], q[D.YB] = g.o4[0] + g.c * math.cos(th), g.o4[1] + g.c * math.sin(th)
        q[9 + self.k] = th
        return q

    def initial_offsets(self) -> list[tuple[float, float] | None]:
        """Per joint, the initial journal - bearing vector [m]; None where centred or ideal."""
        out = []
        for j in range(1, 5):
            r = self.p[f"joint{j}.initial_eccentricity"] * self.p[f"joint{j}.clearance"]
            beta = self.p[f"joint{j}.initial_direction"]
            out.append((r * math.cos(beta), r * math.sin(beta)) if r > 0.0 else None)
        return out

    def _place_journals(self, q: np.ndarray, offsets) -> None:
        """Move the bodies of the configuration q (rod at s = q[S], drive spring relaxed) so that each
        journal sits at its offset from its bearing: J3 moves the lever, J1 turns the EMA and the lever
        (the rod extension stays), J2 moves rod end A, J4 turns the shaft with the rod length kept."""
        g = self.geom
        e1, e2, e3, e4 = ((0.0, 0.0) if e is None else e for e in offsets)
        c3 = e3  # the lever's hole, BH2 at the origin
        ext = g.d0 + q[D.S]
        p1 = g.p1
        pe_ideal = (p1[0] + ext * math.cos(q[D.PSI]), p1[1] + ext * math.sin(q[D.PSI]))
        # rod eye: at ext from BH1 and at the input arm a from the lever hole, shifted by -e1
        pe = _circle_meet(p1, ext, (c3[0] - e1[0], c3[1] - e1[1]), g.a, pe_ideal)
        psi = math.atan2(pe[1] - p1[1], pe[0] - p1[0])
        phi = math.atan2(pe[1] + e1[1] - c3[1], pe[0] + e1[0] - c3[0]) + g.gamma
        xa, ya = c3[0] + g.b * math.cos(phi) - e2[0], c3[1] + g.b * math.sin(phi) - e2[1]
        # rod end B: at L from A and at the lever arm c from the shaft axis, shifted by -e4
        o4 = g.o4
        pb = _circle_meet((xa, ya), g.rod_len, (o4[0] - e4[0], o4[1] - e4[1]), g.c, (q[D.XB], q[D.YB]))
        th = math.atan2(pb[1] + e4[1] - o4[1], pb[0] + e4[0] - o4[0])
        q[D.PSI], q[D.X3], q[D.Y3], q[D.PHI] = psi, c3[0], c3[1], phi
        q[D.XA], q[D.YA], q[D.XB], q[D.YB] = xa, ya, pb[0], pb[1]
        q[9 + self.k] = th

    def reset(self):
        n = self.n
        y = np.zeros(2 * n + 1)
        y[:n] = self.ideal_configuration(0.0)
        offsets = self.initial_offsets()
        if any(offsets):  # journals off-centre: close the mechanism around them (all zero: centred, as before)
            self._place_journals(y[:n], offsets)
        v0 = float(self.p["initial.rod_velocity"])
        if v0 != 0.0:
            eps = 1e-7
            y[n:2 * n] = (self.ideal_configuration(eps) - self.ideal_configuration(-eps)) / (2 * eps) * v0
        self.t = 0.0
        self.y = y
        self.h = min(1e-6, self.hmax)
        self.flags = np.zeros(4, dtype=np.int64)
        self.vd0 = np.full(4, self.p["contact.onset_velocity_floor"])
        self.mode = np.zeros(MODE_SIZE, dtype=np.int64)  # integration method and stiffness counters
        self.mode[M_JAC_AGE] = -1
        self.jac = np.zeros((2 * n + 1, 2 * n + 1))  # the stiff method's Jacobian, kept between steps
        self.stats = np.zeros(STATS_SIZE, dtype=np.int64)
        self.aux = np.zeros(D.AUX_SIZE)
        self._set_profiles(self._prof0)
        self._out_buf = np.zeros(D.N_OUTPUTS)
        self._out_u = None

    # --- stepping ----------------------------------------------------------
    def step(self, h: float, nut_velocity: float, load_torque: float, t_start: float | None = None) -> bool:
        """Advance from t_start (default: the model time) by h with inputs held.

        Returns False on a numerical failure (the state is then unchanged)."""
        t0 = self.t if t_start is None else float(t_start)
        hn, ok = advance_or_keep(t0, t0 + h, self.y, self.h, self.flags, self.vd0, self.mode, self.jac,
                                 float(nut_velocity), float(load_torque), self.G, self.cb, self.om, self.sl,
                                 self.atol, self.rtol, self.hmax, self.stats, self.aux)
        if not ok:
            return False
        self.t, self.h = t0 + h, hn
        self._out_u = None
        return True

    def derivatives(self, t, x, u, flags=None, vd0=None):
        """Pure right-hand side dx/dt = f(t, x, u); also returns the aux vector."""
        aux = np.zeros(D.AUX_SIZE)
        dx = evaluate(np.asarray(x, dtype=float), float(u[0]), float(u[1]), self.G, self.cb, self.om, self.sl,
                      self.flags if flags is None else flags, self.vd0 if vd0 is None else vd0, aux)
        return dx, aux

    def output_values(self, nut_velocity: float, load_torque: float) -> list[float]:
        """The outputs (OUTPUT_NAMES order) at the model's state and these inputs; cached until the
        state or the inputs change (a master reads them several times per step).  Indexing gives any
        of them; the wear figures join the list when one is first read (`_Outputs.complete()`)."""
        key = (nut_velocity, load_torque)
        if self._out_u != key:
            self.last_aux = np.zeros(D.AUX_SIZE)
            output_vector(self.y, float(nut_velocity), float(load_torque), self.G, self.cb, self.om, self.sl,
                          self.flags, self.vd0, self.last_aux, self._out_buf)
            self._out_u, self._out = key, _Outputs(self._out_buf.tolist(), self)
        return self._out

    def outputs(self, nut_velocity: float, load_torque: float) -> dict:
        return dict(zip(OUTPUT_NAMES, self.output_values(nut_velocity, load_torque).complete()))

    def wear_outputs_cached(self) -> list[float]:
        """wear_outputs, kept while the profiles do not evolve (and until the state changes)."""
        if self._wear_out is None or self.G[W.G_WEVOLVE] > 0.5:
            self._wear_out = self.wear_outputs()
        return self._wear_out

    def energy(self) -> float:
        """Kinetic + elastic + gravitational energy (drive spring, hinge spring, flexible rod; contact
        excluded) [J]."""
        n, k, G = self.n, self.k, self.G
        q, v = self.y[:n], self.y[n:2 * n]
        M = self.mass_matrix()
        e = 0.5 * v @ M @ v
        g = np.array([G[D.G_GX], G[D.G_GY]])
        if g.any():
            u = np.array([math.cos(q[D.PSI]), math.sin(q[D.PSI])])
            p1 = np.array(self.geom.p1)
            dc = G[D.G_D0] + q[D.S] - 0.5 * G[D.G_ACT]
            e -= g @ (G[D.G_MH] * (p1 + G[D.G_DH] * u) + G[D.G_MROD] * (p1 + dc * u))
            e -= g @ (G[D.G_M3] * q[D.X3:D.Y3 + 1])
            e -= g @ ((G[D.G_MAA] + G[D.G_MAB]) * q[D.XA:D.YA + 1] + (G[D.G_MBB] + G[D.G_MAB]) * q[D.XB:D.YB + 1])
        e += 0.5 * G[D.G_KD] * (self.y[2 * n] - q[D.S]) ** 2
        e += 0.5 * G[D.G_KH] * (q[9 + k] - G[D.G_TH0]) ** 2
        if k:
            e += 0.5 * np.sum(self.om**2 * q[9:9 + k] ** 2)
            ell = math.hypot(q[D.XB] - q[D.XA], q[D.YB] - q[D.YA])
            e += 0.5 * G[D.G_KAX] * (ell - G[D.G_L]) ** 2
        return float(e)

    def mass_matrix(self) -> np.ndarray:
        n, k, G = self.n, self.k, self.G
        q = self.y[:n]
        M = np.zeros((n, n))
        dc = G[D.G_D0] + q[D.S] - 0.5 * G[D.G_ACT]
        M[0, 0] = G[D.G_IH] + G[D.G_IROD] + G[D.G_MROD] * dc * dc
        M[1, 1] = G[D.G_MROD]
        M[2, 2] = M[3, 3] = G[D.G_M3]
        M[4, 4] = G[D.G_I3]
        M[5, 5] = M[6, 6] = G[D.G_MAA]
        M[7, 7] = M[8, 8] = G[D.G_MBB]
        M[5, 7] = M[7, 5] = M[6, 8] = M[8, 6] = G[D.G_MAB]
        if k:
            d = np.array([q[D.XB] - q[D.XA], q[D.YB] - q[D.YA]])
            t = d / np.linalg.norm(d)
            nn = np.array([-t[1], t[0]])
            for i in range(k):
                cA = self.cb[0, i] * t + self.cb[1, i] * nn
                cB = self.cb[2, i] * t + self.cb[3, i] * nn
                M[5:7, 9 + i] = M[9 + i, 5:7] = cA
                M[7:9, 9 + i] = M[9 + i, 7:9] = cB
                M[9 + i, 9 + i] = 1.0
        M[9 + k, 9 + k] = G[D.G_ISH]
        return M

    # --- state ---------------------------------------------------------------
    def get_state(self) -> dict:
        return {
            "t": self.t, "y": self.y.copy(), "h": self.h, "flags": self.flags.copy(),
            "vd0": self.vd0.copy(), "stats": self.stats.copy(), "aux": self.aux.copy(), "mode": self.mode.copy(),
            "jac": self.jac.copy(), "profiles": self.profiles.copy(),
        }

    def set_state(self, state: dict):
        s = copy.deepcopy(state)
        self.t, self.y, self.h = s["t"], s["y"], s["h"]
        self.flags, self.vd0, self.stats, self.aux, self.mode = s["flags"], s["vd0"], s["stats"], s["aux"], s["mode"]
        self.jac = s["jac"]
        if "profiles" in s:  # the worn profiles live in G (wear.py)
            self._set_profiles(s["profiles"])
        self._out_u = None
