"""The transport-velocity formulation (Adami, Hu & Adams 2013) as PySPH's TVFScheme assembles
it: summation density, the dummies' pressure from the fluid, the background pressure
p_b = rho0 c0^2 in the advection velocity only, the A term, and the kick-drift-kick step (one
evaluation per step); Morris viscosity with dummy velocities extrapolated from the fluid, no
shifting. Kept as the formulation the issue starts from: in start-up Poiseuille flow at 20
across it disorders from cell Re 10 (docs/physics.md, "Schemes at high cell Reynolds number")."""

from ..errors import ParameterError
from ..kernels import kick_drift_kick, smoothing, transport_velocity, tvf_state
from .base import Scheme, StepPlan, ZeroSlots


class TransportVelocityScheme(Scheme):
    name = "tvf"
    description = ("transport velocity (Adami et al. 2013) p_b = rho0 c0^2 with the A term, summation density, "
                   "dummy pressure from the fluid, kick-drift-kick")
    viscosity_model = "morris"
    wall_velocity = "extrapolated"
    shifting_coefficient = 0.0
    density_diffusion = 0.0
    #: p_b / (rho0 c0^2)
    background_pressure = 1.0
    #: the coefficient of the A term (1: Adami et al.; 0: none)
    transport_stress = 1.0

    def __init__(self, numerics=None):
        super().__init__(numerics)
        if self.viscosity_model != "morris" or self.wall_velocity != "extrapolated":
            raise ParameterError("numerics: the tvf scheme is built for viscosity_model 'morris' and wall_velocity "
                                 f"'extrapolated'; got {self.viscosity_model!r}, {self.wall_velocity!r}")
        if self.shifting_coefficient or self.density_diffusion:
            raise ParameterError("numerics: the tvf scheme has no particle shift and no density diffusion (its "
                                 "densities are SPH sums); leave shifting_coefficient and density_diffusion at 0")

    def fill_params(self, params, resolved) -> None:
        n = resolved.numerics
        params.background_pressure = self.background_pressure * resolved.bulk_modulus
        params.transport_stress = self.transport_stress
        params.summation_scale = 1.0 / smoothing.lattice_sum(n.kernel, n.dim, resolved.smoothing_length, n.dx)

    def step_plan(self, ctx, boundary_launches=()) -> StepPlan:
        """[first step: the evaluation at n] | dt | kick-drift, evaluation at n+1, kick."""
        if boundary_launches:
            raise ParameterError("the tvf scheme (kick-drift-kick) does not take open boundaries (entry/exit "
                                 "layers); use delta_plus or default")
        #: a_b and v~ - v per particle (the tests read them)
        self.transport = transport = transport_velocity.make_transport(ctx)
        state = [tvf_state.record_summation(ctx), tvf_state.record_wall_state(ctx)]

        def evaluation():
            return [*state, transport_velocity.record(ctx, transport, ctx.accel_max[0])]

        return StepPlan(
            before_dt=tuple(evaluation()),
            after_dt=(kick_drift_kick.record_kick_drift(ctx, transport), ZeroSlots(ctx.accel_max[0]), *evaluation(),
                      kick_drift_kick.record_kick(ctx)),
            refresh=(state[1],),
            carries_evaluation=True,
        )
