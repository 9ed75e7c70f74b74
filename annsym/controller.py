"""The adaptive neural-network controller (eqs. 13–24) and its update laws (eqs. 25–29).

:class:`ControllerBuilder` builds, for one robot and one N_h, the named CasADi Functions

- ``qd_desired``  — e1 (13) and q̇_d (15) with the null-space term for m < n;
- ``robust_term`` — γ1 (23);
- ``nn_forward``  — the two-layer network (6)–(9);
- ``control_torque`` — τ = F̂1 − K2 e2 − γ1 (18) with e1, e2, Z̄1;
- ``adaptation_rhs`` — the continuous laws (25)–(27) with their projection branches;
- ``controller_step`` — the sampled form of SPEC §7: τ and the next adaptive state.

Gains and bounds are runtime inputs (:data:`annsym.layout.PARAM_INPUTS`); structural
sizes are fixed when the Functions are built. ``sym`` selects scalar (``ca.SX``, unrolled)
or matrix (``ca.MX``, loops) graphs from the same code.
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import casadi as ca

from annsym import network
from annsym.layout import MEASUREMENT_INPUTS, PARAM_INPUTS, SAMPLE_PERIOD, STATE_PORTS, Port
from annsym.robot import RobotModel

Sym = ca.SX | ca.MX


class TorqueTerms(NamedTuple):
    """Intermediate signals of one control evaluation (all column vectors)."""

    tau: Sym
    e1: Sym
    e2: Sym
    qd_d: Sym
    zbar: Sym
    net: network.NetworkEval
    gamma: Sym


class ControllerBuilder:
    """Builds the controller Functions for ``robot`` with ``n_hidden`` hidden neurons."""

    def __init__(self, robot: RobotModel, n_hidden: int = 60, sym: type = ca.SX) -> None:
        if n_hidden < 1:
            raise ValueError(f"N_h must be >= 1, got {n_hidden}")
        self.robot = robot
        self.sym = sym
        n, m, p = robot.n, robot.m, robot.p
        self.sizes = {"n": n, "m": m, "p": p, "N_h": n_hidden, "N_i": 4 * m + n, "N_z": 4 * m + n + 1}

    # --- symbols ------------------------------------------------------------------------
    def _symbols(self, ports: tuple[Port, ...]) -> dict[str, Sym]:
        return {port.name: self.sym.sym(port.name, *port.shape(self.sizes)) for port in ports}

    # --- pieces -------------------------------------------------------------------------
    def desired_joint_velocity(
        self, q: Sym, phi_hat: Sym, x: Sym, xd: Sym, xd_dot: Sym, K1: Sym, lam: Sym
    ) -> tuple[Sym, Sym]:
        """e1 = x − x_d (13) and q̇_d = Ĵ⁺(ẋ_d − K1 e1) + (I − Ĵ⁺Ĵ)λ (15).

        Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹ is applied through linear solves; for m = n it is Ĵ⁻¹ and the
        null-space term vanishes identically, so it is not built.
        """
        e1 = x - xd
        J = self.robot.jacobian(q, phi_hat)
        v = xd_dot - K1 * e1
        if self.sizes["m"] == self.sizes["n"]:
            return e1, ca.solve(J, v)
        JJt = ca.mtimes(J, J.T)
        qd_d = ca.mtimes(J.T, ca.solve(JJt, v))
        qd_d += lam - ca.mtimes(J.T, ca.solve(JJt, ca.mtimes(J, lam)))
        return e1, qd_d

    @staticmethod
    def robust(e2: Sym, delta_M: Sym, epsilon: Sym, k_u: Sym) -> Sym:
        """γ1 = δ_M1 tanh(2 k_u δ_M1 e2 / ε1), elementwise (23)."""
        return delta_M * ca.tanh(2 * k_u * delta_M * e2 / epsilon)

    def torque_terms(self, meas: dict[str, Sym], state: dict[str, Sym], par: dict[str, Sym]) -> TorqueTerms:
        """τ = F̂1 − K2 e2 − γ1 (18) with F̂1 = Ŵ1 σ(V̂1 Z̄1) (21)."""
        e1, qd_d = self.desired_joint_velocity(
            meas["q"], state["phi_hat"], meas["x"], meas["xd"], meas["xd_dot"], par["K1"], par["lambda"]
        )
        e2 = meas["qd"] - qd_d
        zbar = ca.vertcat(1, e1, e2, meas["xd"], meas["xd_dot"], meas["xd_ddot"])
        net = network.evaluate(state["W"], state["V"], zbar)
        gamma = self.robust(e2, par["delta_M"], par["epsilon"], par["k_u"])
        tau = net.y - par["K2"] * e2 - gamma
        return TorqueTerms(tau, e1, e2, qd_d, zbar, net, gamma)

    def phi_rate(self, q: Sym, t: TorqueTerms, phi_hat: Sym, par: dict[str, Sym]) -> Sym:
        """φ̂̇_J = Γ_β Y_J(q, q̇_d)ᵀ e1, zeroed where φ̂ is at (or past) a bound of its box
        and the law points outwards (25)."""
        g = par["gamma_beta"] * ca.mtimes(self.robot.regressor(q, t.qd_d).T, t.e1)
        blocked = ca.logic_or(
            ca.logic_and(phi_hat <= par["phi_lo"], g <= 0),
            ca.logic_and(phi_hat >= par["phi_hi"], g > 0),
        )
        return ca.if_else(blocked, 0, g)

    @staticmethod
    def weighted_trace(M: Sym, gamma_diag: Sym) -> Sym:
        """Tr(M Γ⁻¹ Mᵀ) for Γ = diag(gamma_diag): Σ_j (Σ_i M_ij²) / γ_j."""
        return ca.mtimes(ca.sum1(M * M), 1 / gamma_diag)

    @staticmethod
    def _projection_rate(trace: Sym, bound: Sym, c: Sym) -> Sym:
        """Coefficient κ of the projection term κ·M of (26)/(27): c / Tr when the trace is at
        (or numerically past) its bound and the unprojected law would increase it
        (c ≤ 0, since dTr/dt = −2c), else 0. Keeps the trace constant (SPEC §5)."""
        active = ca.logic_and(trace >= bound, c <= 0)
        return ca.if_else(active, c / ca.fmax(trace, bound), 0)

    def weight_rates(self, t: TorqueTerms, state: dict[str, Sym], par: dict[str, Sym]) -> dict[str, Sym]:
        """The laws (26)–(27) in rank-one form, shared by the continuous and sampled forms.

        Ŵ̇1 = −e2 (s1∘γ_w)ᵀ + κ_W Ŵ1 and V̂̇1 = −u (Z̄1∘γ_v)ᵀ + κ_V V̂1 with
        u = (Ŵ1ᵀ e2)_(2..) ∘ σ′(a) (SPEC §4.6), c_W = e2ᵀŴ1 s1, c_V = uᵀ a, and the
        traces L_W, L_V of the current weights.
        """
        W, V = state["W"], state["V"]
        net = t.net
        u = ca.mtimes(W[:, 1:].T, t.e2) * net.dsigma
        L_W = self.weighted_trace(W, par["gamma_w"])
        L_V = self.weighted_trace(V, par["gamma_v"])
        c_W = ca.dot(t.e2, ca.mtimes(W, net.s1))
        c_V = ca.dot(u, net.a)
        return {
            "u": u,
            "w_W": net.s1 * par["gamma_w"],
            "w_V": t.zbar * par["gamma_v"],
            "L_W": L_W,
            "L_V": L_V,
            "c_W": c_W,
            "c_V": c_V,
            "kappa_W": self._projection_rate(L_W, par["W_m"], c_W),
            "kappa_V": self._projection_rate(L_V, par["V_m"], c_V),
        }

    # --- Functions ----------------------------------------------------------------------
    def _function(self, name: str, ins: dict[str, Sym], outs: dict[str, Sym]) -> ca.Function:
        return ca.Function(name, list(ins.values()), list(outs.values()), list(ins), list(outs))

    @cached_property
    def qd_desired(self) -> ca.Function:
        """``qd_desired(q, phi_hat, x, xd, xd_dot, K1, lambda) -> e1, qd_d`` (13), (15)."""
        ins = self._symbols(MEASUREMENT_INPUTS[:1] + STATE_PORTS[:1] + MEASUREMENT_INPUTS[2:5])
        ins.update(self._symbols(PARAM_INPUTS[:1] + PARAM_INPUTS[2:3]))
        e1, qd_d = self.desired_joint_velocity(*ins.values())
        return self._function("qd_desired", ins, {"e1": e1, "qd_d": qd_d})

    @cached_property
    def robust_term(self) -> ca.Function:
        """``robust_term(e2, delta_M, epsilon, k_u) -> gamma`` (23)."""
        ins = {"e2": self.sym.sym("e2", self.sizes["n"])}
        ins.update(self._symbols(tuple(p for p in PARAM_INPUTS if p.name in ("delta_M", "epsilon", "k_u"))))
        return self._function("robust_term", ins, {"gamma": self.robust(*ins.values())})

    @cached_property
    def nn_forward(self) -> ca.Function:
        """``nn_forward(zbar, W, V) -> y, sigma_hat, dsigma, s1`` (6)–(9)."""
        return network.build_network(self.sizes["n"], self.sizes["N_h"], self.sizes["N_i"])

    def _io(self) -> tuple[dict[str, Sym], dict[str, Sym], dict[str, Sym]]:
        return self._symbols(MEASUREMENT_INPUTS), self._symbols(STATE_PORTS), self._symbols(PARAM_INPUTS)

    @cached_property
    def control_torque(self) -> ca.Function:
        """``control_torque(meas..., state..., params...) -> tau, e1, e2, qd_d, zbar`` (18)."""
        meas, state, par = self._io()
        t = self.torque_terms(meas, state, par)
        outs = {"tau": t.tau, "e1": t.e1, "e2": t.e2, "qd_d": t.qd_d, "zbar": t.zbar}
        return self._function("control_torque", meas | state | par, outs)

    @cached_property
    def adaptation_rhs(self) -> ca.Function:
        """``adaptation_rhs(meas..., state..., params...) -> phi_hat_dot, W_dot, V_dot,
        tau, e1, e2`` — the continuous laws (25)–(27) with their projection branches."""
        meas, state, par = self._io()
        t = self.torque_terms(meas, state, par)
        r = self.weight_rates(t, state, par)
        phi_dot = self.phi_rate(meas["q"], t, state["phi_hat"], par)
        W_dot = -ca.mtimes(t.e2, r["w_W"].T) + r["kappa_W"] * state["W"]
        V_dot = -ca.mtimes(r["u"], r["w_V"].T) + r["kappa_V"] * state["V"]
        outs = {"phi_hat_dot": phi_dot, "W_dot": W_dot, "V_dot": V_dot, "tau": t.tau, "e1": t.e1, "e2": t.e2}
        return self._function("adaptation_rhs", meas | state | par, outs)

    def sampled_update(
        self, meas: dict[str, Sym], state: dict[str, Sym], par: dict[str, Sym], Ts: Sym
    ) -> dict[str, Sym]:
        """τ and the next adaptive state of SPEC §7 as expressions.

        One explicit-Euler step of (25)–(27), then the exact projection onto the constraint
        set: φ̂ clipped to its box; M⁺ = αM − Ts·u wᵀ scaled by √(bound/Tr(M⁺Γ⁻¹M⁺ᵀ)) when
        that trace exceeds its bound. The trace of the rank-one update is expanded exactly,
        Tr = α² L − 2αTs c + Ts² ‖u‖² Σ_j γ_j w_j²/γ_j², so it costs O(N_h + N_z) instead
        of another pass over the matrix; the scale folds into α and u (one pass in all).
        """
        t = self.torque_terms(meas, state, par)
        r = self.weight_rates(t, state, par)
        phi_dot = self.phi_rate(meas["q"], t, state["phi_hat"], par)
        phi_next = ca.fmin(ca.fmax(state["phi_hat"] + Ts * phi_dot, par["phi_lo"]), par["phi_hi"])
        W_next = self._scaled_rank_one_step(
            state["W"], t.e2, r["w_W"], par["gamma_w"], r["L_W"], r["c_W"], r["kappa_W"], par["W_m"], Ts
        )
        V_next = self._scaled_rank_one_step(
            state["V"], r["u"], r["w_V"], par["gamma_v"], r["L_V"], r["c_V"], r["kappa_V"], par["V_m"], Ts
        )
        return {"tau": t.tau, "phi_hat_next": phi_next, "W_next": W_next, "V_next": V_next, "e1": t.e1, "e2": t.e2}

    @staticmethod
    def _scaled_rank_one_step(
        M: Sym, u: Sym, w: Sym, gamma: Sym, L: Sym, c: Sym, kappa: Sym, bound: Sym, Ts: Sym
    ) -> Sym:
        """M⁺ = s·(αM − Ts u wᵀ), α = 1 + Ts κ, s = min(1, √(bound / Tr(M⁺Γ⁻¹M⁺ᵀ)))."""
        alpha = 1 + Ts * kappa
        trace = alpha * alpha * L - 2 * alpha * Ts * c + Ts * Ts * ca.dot(u, u) * ca.dot(w * w, 1 / gamma)
        scale = ca.if_else(trace > bound, ca.sqrt(bound / ca.fmax(trace, bound)), 1)
        return (scale * alpha) * M - ca.mtimes(u * (scale * Ts), w.T)

    @cached_property
    def controller_step(self) -> ca.Function:
        """``controller_step(meas..., state..., params..., Ts) -> tau, phi_hat_next, W_next,
        V_next, e1, e2`` — one sample of the sampled controller (SPEC §7)."""
        meas, state, par = self._io()
        Ts = self.sym.sym(SAMPLE_PERIOD.name)
        outs = self.sampled_update(meas, state, par, Ts)
        return self._function("controller_step", meas | state | par | {"Ts": Ts}, outs)
