"""Every numerical tolerance of the test suite, named, with the reason for its size."""

# --- symbolic model (issue: verified PUMA 560 model) ---------------------------------------
#: x(0) against the closed form (a2 + a3, -d3, d4): pure rounding of a few products.
FK_ZERO_ABS = 1e-12
#: Property 1 residual J v - Y phi: the same polynomial evaluated two ways.
REGRESSOR_ABS = 1e-12
#: central finite differences of h, step 1e-6: truncation O(h^2) + rounding O(eps/h).
JACOBIAN_FD_REL = 1e-8
#: skew-symmetry of Mdot - 2V (Property 3), relative to |M| |qd|.
SKEW_ABS = 1e-10
#: energy drift of a frictionless free swing over 2 s (RK4, 1e-4 s).
ENERGY_REL = 1e-6
