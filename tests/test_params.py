"""warpsph.params: validation (ParameterError naming the parameter), the derived sound
speed / bulk modulus (Morris et al.'s criteria) and the time-step limits (eqs. 13, 14,
acoustic)."""

import math

import pytest

import reference as R
import reference_step as RS
import warpsph
from warpsph.errors import ParameterError
from warpsph.params import FlowScales, FluidParams, NumericsParams
from warpsph.resolved import resolve

NAN = float("nan")
SCALES = dict(velocity=2.5e-5, length=1e-3, body_force=2e-4)


@pytest.mark.parametrize("kwargs,name", [
    (dict(viscosity=0.0), "fluid.viscosity"),
    (dict(viscosity=-1e-3), "fluid.viscosity"),
    (dict(viscosity=NAN), "fluid.viscosity"),
    (dict(viscosity=math.inf), "fluid.viscosity"),
    (dict(viscosity="1e-3"), "fluid.viscosity"),
    (dict(density=0.0), "fluid.density"),
    (dict(density=-1000.0), "fluid.density"),
    (dict(density=NAN), "fluid.density"),
    (dict(bulk_modulus=-1.0), "fluid.bulk_modulus"),
    (dict(sound_speed=0.0), "fluid.sound_speed"),
    (dict(bulk_modulus=1.0, sound_speed=1.0), "fluid.bulk_modulus"),
])
def test_fluid_rejects(kwargs, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        FluidParams(**kwargs)


@pytest.mark.parametrize("kwargs,name", [
    (dict(dx=0.0), "numerics.dx"),
    (dict(dx=-1e-4), "numerics.dx"),
    (dict(dx=NAN), "numerics.dx"),
    (dict(dx=1e-4, h_factor=0.0), "numerics.h_factor"),
    (dict(dx=1e-4, h_factor=-1.1), "numerics.h_factor"),
    (dict(dx=1e-4, h_factor=NAN), "numerics.h_factor"),
    (dict(dx=1e-4, kernel="quintic"), "numerics.kernel"),
    (dict(dx=1e-4, precision="fp16"), "numerics.precision"),
    (dict(dx=1e-4, viscosity_model="sph"), "numerics.viscosity_model"),
    (dict(dx=1e-4, wall_velocity="mirror"), "numerics.wall_velocity"),
    (dict(dx=1e-4, dim=4), "numerics.dim"),
    (dict(dx=1e-4, dim=1), "numerics.dim"),
    (dict(dx=1e-4, fixed_dt=-1e-5), "numerics.fixed_dt"),
    (dict(dx=1e-4, fixed_dt=NAN), "numerics.fixed_dt"),
    (dict(dx=1e-4, repulsion_strength=-1.0), "numerics.repulsion_strength"),
    (dict(dx=1e-4, repulsion_strength=NAN), "numerics.repulsion_strength"),
    (dict(dx=1e-4, repulsion_cutoff=0.0), "numerics.repulsion_cutoff"),
    (dict(dx=1e-4, neighbour_skin=-1e-6), "numerics.neighbour_skin"),
    (dict(dx=1e-4, density_variation=0.0), "numerics.density_variation"),
    (dict(dx=1e-4, density_diffusion=-0.1), "numerics.density_diffusion"),
    (dict(dx=1e-4, shifting_coefficient=-1.0), "numerics.shifting_coefficient"),
    (dict(dx=1e-4, shifting_coefficient=NAN), "numerics.shifting_coefficient"),
    (dict(dx=1e-4, shift_max_fraction=-0.1), "numerics.shift_max_fraction"),
    (dict(dx=1e-4, density_reinit_every=-1), "numerics.density_reinit_every"),
    (dict(dx=1e-4, density_reinit_every=2.5), "numerics.density_reinit_every"),
])
def test_numerics_rejects(kwargs, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        NumericsParams(**kwargs)


@pytest.mark.parametrize("kwargs,name", [
    (dict(velocity=0.0, length=1e-3), "scales.velocity"),
    (dict(velocity=1e-5, length=-1e-3), "scales.length"),
    (dict(velocity=1e-5, length=1e-3, body_force=-1.0), "scales.body_force"),
    (dict(velocity=1e-5, length=1e-3, body_force=NAN), "scales.body_force"),
])
def test_scales_reject(kwargs, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        FlowScales(**kwargs)


def test_unknown_scheme():
    with pytest.raises(ParameterError, match="scheme"):
        NumericsParams.for_scheme("fancy", dx=1e-4)
    with pytest.raises(ParameterError, match="scheme"):
        warpsph.poiseuille(n_across=8, scheme="fancy")
    # the known ones map to their pair
    assert NumericsParams.for_scheme("paper", dx=1e-4).scheme == "paper"
    n = NumericsParams.for_scheme("default", dx=1e-4)
    assert (n.viscosity_model, n.wall_velocity) == ("morris", "extrapolated")


def test_scheme_shifting():
    """Shifting is part of the default scheme (A = 5), not of the paper's (A = 0); an explicit
    value wins, and the label of a scheme with changed shifting says so."""
    assert NumericsParams.for_scheme("default", dx=1e-4).shifting_coefficient == 5.0
    assert NumericsParams(dx=1e-4).scheme == "default" and NumericsParams(dx=1e-4).label == "default"
    assert NumericsParams.for_scheme("paper", dx=1e-4).shifting_coefficient == 0.0
    off = NumericsParams.for_scheme("default", dx=1e-4, shifting_coefficient=0.0)
    assert off.shifting_coefficient == 0.0 and off.scheme == "default"
    assert off.label == "default (shifting_coefficient=0.0)"
    paper_shifted = NumericsParams.for_scheme("paper", dx=1e-4, shifting_coefficient=2.0)
    assert paper_shifted.label == "paper (shifting_coefficient=2.0)"
    mixed = NumericsParams(dx=1e-4, scheme="paper", viscosity_model="morris")
    assert (mixed.viscosity_model, mixed.wall_velocity, mixed.shifting_coefficient) == ("morris", "prescribed", 0.0)
    p = resolve(FluidParams(), NumericsParams(dx=1e-4, density_diffusion=0.1), FlowScales(**SCALES)).to_warp()
    assert p.shifting_coefficient == pytest.approx(5.0) and p.shift_max == pytest.approx(1e-5)


def test_periodic_length_too_short():
    """L_x must exceed 2 (support + skin) = 2 (3.3 + 0.1) dx = 6.8 dx."""
    numerics = NumericsParams(dx=1e-4)
    with pytest.raises(ParameterError, match="periodic length"):
        resolve(FluidParams(), numerics, FlowScales(**SCALES), periodic_x=(0.0, 6.8e-4))
    with pytest.raises(ParameterError, match="periodic_x length"):
        resolve(FluidParams(), numerics, FlowScales(**SCALES), periodic_x=(0.0, -1.0))
    resolve(FluidParams(), numerics, FlowScales(**SCALES), periodic_x=(0.0, 6.81e-4))  # just long enough


def test_body_force_must_be_finite():
    with pytest.raises(ParameterError, match="body_force"):
        resolve(FluidParams(), NumericsParams(dx=1e-4), FlowScales(**SCALES), body_force=(NAN, 0.0))


def test_poiseuille_needs_four_across():
    with pytest.raises(ParameterError, match="n_across"):
        warpsph.poiseuille(n_across=3)
    with pytest.raises(ParameterError, match="n_across"):
        warpsph.couette(n_across=2)
    with pytest.raises(ParameterError, match="n_across"):
        warpsph.poiseuille(n_across=8.0)
    with pytest.raises(ParameterError, match="viscosity"):
        warpsph.poiseuille(n_across=8, viscosity=0.0)
    with pytest.raises(ParameterError, match="plate_velocity"):
        warpsph.couette(n_across=8, plate_velocity=-1.0)
    with pytest.raises(ParameterError, match="numerics.kernel"):
        warpsph.poiseuille(n_across=8, kernel="quintic")


def test_unknown_device():
    case = warpsph.poiseuille(n_across=4)
    with pytest.raises(ParameterError, match="device 'nonsense'"):
        warpsph.Simulation(case, device="nonsense")


# ---------------------------------------------------------------------- derived values
def test_default_sound_speed_poiseuille():
    """Morris et al.'s Poiseuille: V = F L^2/(8 nu) = 2.5e-5 m/s; c0^2 = max(V^2 = 6.25e-10,
    nu V/L = 2.5e-8, F L = 2e-7)/0.01 = 2e-5 m^2/s^2 (the force term binds); K = rho0 c0^2 =
    0.02 Pa. Exact arithmetic, so 1e-14."""
    case = warpsph.poiseuille(n_across=20)
    p = case.params
    F, L, nu = 2e-4, 1e-3, 1e-6
    V = F * L * L / (8 * nu)
    assert V == pytest.approx(2.5e-5, rel=1e-14)
    assert p.scales.velocity == pytest.approx(V, rel=1e-14)
    c0_sq = max(V * V, nu * V / L, F * L) / 0.01
    assert c0_sq == pytest.approx(2e-5, rel=1e-14)
    assert p.sound_speed == pytest.approx(math.sqrt(c0_sq), rel=1e-14)
    assert p.sound_speed == pytest.approx(RS.morris_c0(F, L, nu)[0], rel=1e-14)
    assert p.bulk_modulus == pytest.approx(1000.0 * c0_sq, rel=1e-14)
    assert p.bulk_modulus == pytest.approx(0.02, rel=1e-14)
    # the other derived defaults: h = 1.1 dx, support 3h, skin 0.1 dx, D = V^2, r0 = dx
    dx = 1e-3 / 20
    assert p.smoothing_length == pytest.approx(1.1 * dx, rel=1e-14)
    assert p.support_radius == pytest.approx(3.3 * dx, rel=1e-14)
    assert p.neighbour_skin == pytest.approx(0.1 * dx, rel=1e-14)
    assert p.repulsion_strength == pytest.approx(V * V, rel=1e-14)
    assert p.repulsion_cutoff == pytest.approx(dx, rel=1e-14)
    assert case.info["wall_layers"] == 4  # ceil(3.3)


def test_sound_speed_criteria_each_branch():
    """Each of the three terms of max(V^2, nu V/L, F L) can bind."""
    nu = 1e-6
    # V^2 binds: fast flow, no force
    assert warpsph.params.morris_sound_speed(FlowScales(1.0, 1e-3, 0.0), nu) == pytest.approx(10.0, rel=1e-14)
    # nu V/L binds: very viscous, slow, thin
    c = warpsph.params.morris_sound_speed(FlowScales(1e-6, 1e-6, 0.0), 1.0)
    assert c == pytest.approx(math.sqrt(1.0 * 1e-6 / 1e-6 / 0.01), rel=1e-14)
    # F L binds, and delta enters as 1/delta
    c = warpsph.params.morris_sound_speed(FlowScales(1e-6, 1.0, 1.0), nu, density_variation=0.04)
    assert c == pytest.approx(5.0, rel=1e-14)


def test_explicit_sound_speed_and_bulk_modulus():
    n, s = NumericsParams(dx=1e-4), FlowScales(**SCALES)
    p = resolve(FluidParams(sound_speed=2.0), n, s)
    assert p.sound_speed == 2.0 and p.bulk_modulus == pytest.approx(4000.0, rel=1e-14)
    p = resolve(FluidParams(bulk_modulus=2.15e9), n, s)
    assert p.sound_speed == pytest.approx(math.sqrt(2.15e6), rel=1e-14)


@pytest.mark.parametrize("accel_max", [0.0, 1e-4, 1.0, 1e3, 1e8])
@pytest.mark.parametrize("fluid", [FluidParams(), FluidParams(sound_speed=5.0), FluidParams(viscosity=1.0)])
def test_time_step_limits(accel_max, fluid):
    """dt = min(0.25 sqrt(h/|a|) (eq. 13), 0.125 h^2/nu (eq. 14), 0.25 h/c0) against the
    reference; the parametrisation makes each of the three bind somewhere (checked)."""
    p = resolve(fluid, NumericsParams(dx=5e-5), FlowScales(**SCALES))
    h = 1.1 * 5e-5
    nu = fluid.viscosity / fluid.density
    assert p.acoustic_dt_limit == pytest.approx(0.25 * h / p.sound_speed, rel=1e-14)
    assert p.viscous_dt_limit == pytest.approx(0.125 * h * h / nu, rel=1e-14)
    force = 0.25 * math.sqrt(h / accel_max) if accel_max > 0 else math.inf
    assert p.force_dt_limit(accel_max) == pytest.approx(force, rel=1e-14)
    expected = R.time_step(accel_max, h, nu, p.sound_speed)
    assert p.time_step(accel_max) == pytest.approx(expected, rel=1e-14)
    assert p.time_step(accel_max) == pytest.approx(min(force, p.viscous_dt_limit, p.acoustic_dt_limit), rel=1e-14)


def test_time_step_each_limit_binds():
    s = FlowScales(**SCALES)
    n = NumericsParams(dx=5e-5)
    water = resolve(FluidParams(), n, s)
    assert water.time_step(1e-4) == water.viscous_dt_limit  # eq. 14
    assert water.time_step(1e3) == water.force_dt_limit(1e3)  # eq. 13
    stiff = resolve(FluidParams(sound_speed=5.0), n, s)
    assert stiff.time_step(1e-4) == stiff.acoustic_dt_limit
    assert stiff.acoustic_dt_limit < stiff.viscous_dt_limit < water.acoustic_dt_limit
