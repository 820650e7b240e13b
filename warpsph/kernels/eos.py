"""Equation of state (eq. 7 of the paper) on the density deviation."""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def build(scalar):
    @wp.func
    def pressure(drho: scalar, rho0: scalar, bulk_modulus: scalar):
        """p = K (1 - rho0/rho) = K drho / (rho0 + drho) [Pa], with drho = rho - rho0."""
        return bulk_modulus * drho / (rho0 + drho)

    return pressure


@functools.lru_cache(maxsize=None)
def build_inverse(scalar):
    @wp.func
    def density_deviation(p: scalar, rho0: scalar, bulk_modulus: scalar):
        """drho = rho - rho0 of eq. 7 inverted: rho0 p / (K - p) [kg/m^3]."""
        return rho0 * p / (bulk_modulus - p)

    return density_deviation
