"""The derivation modules whose checks make the report, in report order."""

MODULES = (
    "integrals",
    "rodrigues",
    "theorem43",
    "v_inverse",
    "log_scale",
    "invertibility",
    "theorem52",
    "paper_series",
    "paper_claims",
    "interp_claims",
    "hermite",
    "kernel_series",
    "jacobians",
    "sim2",
    "kernel_checks",
    "real_forms",
    "adjoint",
    "group_jacobians",
    "align",
)
