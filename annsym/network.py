"""The two-layer neural network of eqs. (6)–(9) and the quantities of Lemma 1 (10).

Written with matrix operations only (``mtimes``, elementwise ``exp``), so the same code
builds scalar SX graphs (unrolled C) and matrix MX graphs (C with loops).
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca

Sym = ca.SX | ca.MX


def sigmoid(s: Sym) -> Sym:
    """σ(s) = 1 / (1 + e^(−s)) elementwise (7)."""
    return 1 / (1 + ca.exp(-s))


class NetworkEval(NamedTuple):
    """One evaluation of ŷ = Ŵ σ(V̂ z̄) (9) and its linearisation terms (10).

    ``y`` (N_o): output; ``a`` (N_h): hidden pre-activations V̂ z̄; ``sigma_hat``
    (N_h+1): [1, σ(a)]; ``dsigma`` (N_h): σ′(a); ``s1`` (N_h+1): σ̂ − σ̂′ V̂ z̄ =
    [1, σ(a) − σ′(a)·a] (SPEC §4.6).
    """

    y: Sym
    a: Sym
    sigma_hat: Sym
    dsigma: Sym
    s1: Sym


def evaluate(W: Sym, V: Sym, zbar: Sym) -> NetworkEval:
    """Network output for weights W (N_o×(N_h+1)), V (N_h×(N_i+1)), input z̄ (N_i+1)."""
    return from_preactivation(W, ca.mtimes(V, zbar))


def neuron(a: Sym, sig: Sym | None = None) -> tuple[Sym, Sym, Sym]:
    """σ(a), σ′(a) = σ(1 − σ) and σ − σ′ a for pre-activations a (elementwise; SPEC §4.6).

    ``sig`` = σ(a) when computed elsewhere.
    """
    sig = sigmoid(a) if sig is None else sig
    dsig = sig * (1 - sig)
    return sig, dsig, sig - dsig * a


def from_preactivation(W: Sym, a: Sym) -> NetworkEval:
    """The same, given the hidden pre-activations a = V z̄ (N_h) computed elsewhere."""
    sig, dsig, s1 = neuron(a)
    return NetworkEval(ca.mtimes(W, ca.vertcat(1, sig)), a, ca.vertcat(1, sig), dsig, ca.vertcat(1, s1))


def build_network(n_out: int, n_hidden: int, n_in: int) -> ca.Function:
    """``nn_forward(zbar[N_i+1], W[N_o×(N_h+1)], V[N_h×(N_i+1)]) -> y, sigma_hat, dsigma, s1``."""
    zbar = ca.SX.sym("zbar", n_in + 1)
    W = ca.SX.sym("W", n_out, n_hidden + 1)
    V = ca.SX.sym("V", n_hidden, n_in + 1)
    ev = evaluate(W, V, zbar)
    return ca.Function(
        "nn_forward",
        [zbar, W, V],
        [ev.y, ev.sigma_hat, ev.dsigma, ev.s1],
        ["zbar", "W", "V"],
        ["y", "sigma_hat", "dsigma", "s1"],
    )
