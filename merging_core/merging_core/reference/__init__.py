"""The paper's own formulations, kept as references that tests check the runtime core against (nothing at runtime
calls them): ZXZ Jacobian and Hessian (eq. 3-5), force distribution and objective QPs (§3.1-3.2, eq. 12-13)."""
