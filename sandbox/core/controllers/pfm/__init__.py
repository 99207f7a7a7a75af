"""The standard potential-field law (2.1.6): ``u1 = −∇Pa − ∇Pr − ξ v``.

- :mod:`~sandbox.core.controllers.pfm.compiled`: The compiled step of the standard law (2.1.6), used with numba.
- :mod:`~sandbox.core.controllers.pfm.controller`: The standard potential-field law (2.1.6): ``u1 = −∇Pa − ∇Pr − ξ v``.
"""
