"""The one ``wp.struct`` that carries the run's parameters into every kernel.

Built per scalar type (float32 / float64) so that the arithmetic in the kernels never mixes
precisions. The host side (`warpsph.params.ResolvedParams.to_warp`) fills it from the frozen
parameter dataclasses; all values are SI.
"""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def param_struct(scalar):
    """Return the parameter struct type for ``scalar`` (``wp.float32`` or ``wp.float64``)."""
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class SPHParams:
        inv_h: scalar  # 1/h [1/m]
        kernel_norm: scalar  # alpha_D of the smoothing kernel [1/m^dim]
        support: scalar  # support radius (3h for the Gaussian) [m]
        query_radius: scalar  # support + neighbour skin: the hash-grid query radius [m]
        rho0: scalar  # reference density [kg/m^3]
        mu: scalar  # dynamic viscosity [Pa s]
        bulk_modulus: scalar  # K of eq. 7 [Pa]
        body_force: vec3  # F of eq. 9 [m/s^2]
        repulsion_strength: scalar  # D of eq. 12 [m^2/s^2]
        repulsion_cutoff: scalar  # r0 of eq. 12 [m]
        density_diffusion: scalar  # delta h c0 of the density diffusion term; 0: none [m^2/s]
        shifting_coefficient: scalar  # A of the particle shift -A h |v| dt grad C; 0: no shifting [-]
        shift_max: scalar  # cap on one step's shift [m]
        eta2: scalar  # eta^2 = morris_regularisation h^2 (0.01 h^2), Morris's regularisation of 1/r^2 [m^2]
        x_min: scalar  # periodic box along x: lower end [m]
        period: scalar  # periodic box length L_x [m]; 0 when not periodic

    return SPHParams
