"""delta+-SPH (Sun et al. 2017): the default scheme with Molteni & Colagrossi's density diffusion
(delta = 0.1) and Sun et al.'s particle shift (A = 4, at the fluid's present max speed) in place
of Lind/Skillen's (``kernels/delta_plus.py``); the shift ramps to zero within one support of
open-boundary layers. Ordered and within 0.5 % of the start-up series to cell Re 30 at 20
across, where the default disorders from cell Re 20 (benchmarks/reynolds.py, docs/physics.md).

``delta_plus_tangential``: the same with no wall-normal shift within half a support of walls
(fading back over the second half) and A = 8. Along a curved wall the normal part, which sets
how far the first rows sit from the dummies, ran one periodic wavelength of eq. 17 1.6-2.4 %
fast at 20 across; without it the runs are within 1 % of the FEM (benchmarks/wavy_periodic.py).
With A = 4 and no normal part the rows next to a flat wall paired at cell Re 30 (1.6 % off the
start-up series at t = 0.1 e^2/nu), A = 8 keeps them ordered (0.5 %). With open boundaries it
left the parallel plates at dh/dx 0.05 unsteady (+1.23 % at 2.26 s, delta_plus: -0.32 %,
steady), so it is a variant, not delta_plus itself (docs/physics.md)."""

from ..errors import ParameterError
from ..kernels import delta_plus
from .base import Scheme


class DeltaPlusScheme(Scheme):
    name = "delta_plus"
    description = ("Morris viscosity, extrapolated dummy velocities, density diffusion 0.1, Sun et al. (2017) "
                   "shifting A = 4 at the fluid's max speed")
    viscosity_model = "morris"
    wall_velocity = "extrapolated"
    shifting_coefficient = 4.0
    density_diffusion = 0.1
    #: the shift ramps to zero next to port layers (a truncated support's grad C points out)
    port_ramp = True
    #: the shift without its wall-normal part next to walls (``kernels/rates_morris.build``)
    wall_tangential = False
    #: on the CPU each pair is evaluated once (kernels/rates_morris_pairs.py)
    half_lists = True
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

    def shift_term(self, config):
        return delta_plus.sun_term(config)


class DeltaPlusTangentialScheme(DeltaPlusScheme):
    name = "delta_plus_tangential"
    description = ("delta_plus with Sun et al.'s shift A = 8 and no wall-normal shift within half a support of "
                   "walls (closer to the FEM along curved walls; not yet steady with open boundaries)")
    shifting_coefficient = 8.0
    wall_tangential = True
