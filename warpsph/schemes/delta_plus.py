"""delta+-SPH (Sun et al. 2017): the default scheme with Molteni & Colagrossi's density diffusion
(delta = 0.1) and Sun et al.'s particle shift (at the fluid's present max speed) in place of
Lind/Skillen's (``kernels/delta_plus.py``); the shift ramps to zero within one support of
open-boundary layers and has no wall-normal part within half a support of walls (fading back
over the second half). A = 8, twice Sun et al.'s 4: with the wall-normal part gone, A = 4 let the
rows next to a flat wall pair at cell Re 30 (1.6 % off the start-up series at t = 0.1 e^2/nu),
A = 8 keeps them ordered (0.5 %, benchmarks/reynolds.py); keeping the normal part instead ran a
curved channel 1.6-2.4 % fast at 20 across (benchmarks/wavy_periodic.py, docs/physics.md)."""

from ..errors import ParameterError
from ..kernels import delta_plus
from .base import Scheme


class DeltaPlusScheme(Scheme):
    name = "delta_plus"
    description = ("Morris viscosity, extrapolated dummy velocities, density diffusion 0.1, Sun et al. (2017) "
                   "shifting A = 8 at the fluid's max speed, tangential next to walls")
    viscosity_model = "morris"
    wall_velocity = "extrapolated"
    shifting_coefficient = 8.0
    density_diffusion = 0.1
    #: ordered and within 0.5 % of the start-up series at cell Re 30, 20 across (benchmarks/reynolds.py)
    cell_reynolds_limit = 30.0

    def __init__(self, numerics=None):
        super().__init__(numerics)
        if self.viscosity_model != "morris":
            raise ParameterError(f"numerics.viscosity_model: the delta_plus scheme's shift is part of the Morris "
                                 f"rate pass; choose 'morris', got {self.viscosity_model!r}")

    def fill_params(self, params, resolved) -> None:
        n = resolved.numerics
        params.shift_kernel_ratio = delta_plus.KERNEL_RATIO
        params.inv_w_dx = delta_plus.inverse_w_at_dx(n.kernel, n.dim, resolved.smoothing_length, n.dx)
        params.shift_flow_speed = 1

    def rate_passes(self, ctx, accel_max) -> list:
        return [delta_plus.record(ctx, accel_max)]
