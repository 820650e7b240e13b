"""Flow through a rough fracture: two walls periodic in x and y, driven by a body force along x.

* :func:`rough_fracture`: self-affine walls from generator parameters (``geometry.rough_fracture``:
  Brown's mismatch model, mean aperture and sigma_e / <e> met exactly);
* :func:`fracture_from_maps`: the two walls from height-map files (.npy, CSV/text grids,
  grayscale images) or the fluid volume from a closed mesh file.

The walls are given on their own grid (the generator's ``surface_cells``, the maps' grid);
``geometry.fracture_domain`` resamples them onto the dx column grid, so that two resolutions
of one case see the same surfaces. Columns narrower than 4 dx are treated by ``contact``
("clip", "obstacle" or "error", docs/geometry.md).

The driving is one of: ``reynolds`` -- the body force that gives Re = q / nu (q: the flow rate
per unit width) in the Reynolds equation (local cubic law) on the column grid; ``gradient`` --
a hydraulic gradient J (F = g J); ``body_force`` [m/s^2]. ``case.info`` carries the baseline
for the aperture field as used: the Reynolds equation's hydraulic aperture and flow rate,
Zimmerman-Bodvarsson's estimate and the parallel-plate value, and the contact report.

The fluid starts at rest, or (``initial_flow = "reynolds"``) in the local cubic law's field:
in each column the parabola u = 6 (q_c / e_c) zeta (1 - zeta), zeta = (z - z_lower) / e_c, along
the column's flux q_c of the Reynolds solution. That field is the creeping-flow answer up to
the 3D corrections, so a run from it is steady after a fraction of the viscous start-up (which
the widest columns, e_max^2 / (pi^2 nu), would otherwise set).

The sound speed follows Morris et al.'s criteria with V the fastest local mean velocity of the
Reynolds solution (x 1.5, the parabola's peak) or ``velocity_scale`` [m/s] where given (a
continuation knows the speeds better: the Reynolds equation overestimates the flow of steep
walls) and L = <e>, raised where the Reynolds
solution's pressure variation rho F-driven p' needs it (K delta >= range of p').
"""

from __future__ import annotations

import math

import numpy as np

import geometry

from .. import exact
from ..errors import ParameterError
from ..exact.reynolds_equation import (parallel_plate_aperture, solve_reynolds, zimmerman_bodvarsson_aperture)
from ..params import FlowScales, FluidParams, morris_sound_speed
from ..resolved import resolve
from .arguments import numerics_for, positive
from .domain_case import from_geometry
from .three_d import case_from_domain3d, periodic_box


def _body_force(reynolds, gradient, body_force, e_h: float, nu: float, g: float) -> tuple[float, str]:
    given = [(n, v) for n, v in (("reynolds", reynolds), ("gradient", gradient), ("body_force", body_force))
             if v is not None]
    if len(given) != 1:
        raise ParameterError(f"give exactly one of reynolds, gradient, body_force (got {[n for n, _ in given] or 'none'})")
    name, value = given[0]
    positive(name, value)
    if name == "reynolds":       # q = Re nu = F e_h^3 / (12 nu)
        return 12.0 * nu * nu * value / e_h**3, name
    if name == "gradient":
        return exact.body_force_for_gradient(value, g), name
    return float(value), name


INITIAL_FLOWS = ("rest", "reynolds")


def local_cubic_law_velocity(domain, flux_x: np.ndarray, flux_y: np.ndarray) -> np.ndarray:
    """(N, 3) velocities: in each column the parabola carrying the column's flux per unit width
    (flux_x, flux_y (ny, nx) [m^2/s] at the column centres); zero for the dummies."""
    v = np.zeros((len(domain), 3))
    fluid = domain.kind == geometry.FLUID
    x = domain.positions[fluid]
    i = np.floor(x[:, 0] / domain.dx).astype(np.int64) % flux_x.shape[1]
    j = np.floor(x[:, 1] / domain.dx).astype(np.int64) % flux_x.shape[0]
    e = domain.aperture[j, i]
    zeta = np.clip((x[:, 2] - domain.lower[j, i]) / np.where(e > 0, e, 1.0), 0.0, 1.0)
    shape = np.where(e > 0, 6.0 * zeta * (1.0 - zeta) / np.where(e > 0, e, 1.0), 0.0)
    v[fluid, 0] = shape * flux_x[j, i]
    v[fluid, 1] = shape * flux_y[j, i]
    return v


def fracture_case(surfaces, name: str, n_across: int, reynolds, gradient, body_force, contact: str,
                  viscosity: float, density: float, scheme: str, numerics_kwargs: dict, info: dict,
                  dx: float | None = None, g: float = exact.G, initial_flow: str = "rest",
                  velocity_scale: float | None = None, expected_flow_ratio: float = 1.0):
    """The Case of ``surfaces`` (a ``geometry.FractureSurfaces``) at dx = <e> / n_across (or ``dx``),
    adjusted so that the periods are whole numbers of it (see the module docstring)."""
    if not isinstance(n_across, int) or isinstance(n_across, bool) or n_across < 4:
        raise ParameterError(f"{name}: n_across must be an integer >= 4 (particles across the mean aperture), "
                             f"got {n_across!r}")
    mean_e = surfaces.mean_aperture
    if not mean_e > 0:
        raise ParameterError(f"{name}: the mean aperture of the surfaces is {mean_e:.4e} m; the walls enclose no fluid")
    if dx is None:
        nx = max(1, round(surfaces.Lx * n_across / mean_e))
        dx = surfaces.Lx / nx
    dx = positive("dx", dx)
    ny = round(surfaces.Ly / dx)
    if abs(ny * dx - surfaces.Ly) > 1e-6 * surfaces.Ly:
        raise ParameterError(f"{name}: the width Ly = {surfaces.Ly:.6e} m is not a whole number of dx = {dx:.6e} m "
                             f"(Lx / {round(surfaces.Lx / dx)}); give Lx and Ly in a whole ratio of cells, or dx")
    fluid = FluidParams(density=density, viscosity=viscosity)
    nu = fluid.kinematic_viscosity
    numerics = numerics_for(name, scheme, dx, numerics_kwargs, dim=3)
    domain = from_geometry(geometry.fracture_domain, surfaces, dx, numerics.support_radius,
                           n_layers=numerics.wall_layers, contact=contact, name=name)
    e = domain.aperture
    baseline = solve_reynolds(e, dx, pressure_gradient=1.0, viscosity=fluid.viscosity)
    if not baseline.flow_rate > 0:
        raise ParameterError(f"{name}: no flow path along x through the aperture field (the contacts block it)")
    force, driving = _body_force(reynolds, gradient, body_force, baseline.hydraulic_aperture, nu, g)
    if initial_flow not in INITIAL_FLOWS:
        raise ParameterError(f"{name}: initial_flow must be one of {', '.join(INITIAL_FLOWS)}; got {initial_flow!r}")
    G = density * force                                   # the equivalent pressure gradient [Pa/m]
    q_reynolds = baseline.flow_rate * G
    column_qx = 0.5 * (baseline.face_flux_x + np.roll(baseline.face_flux_x, 1, axis=1)) * G
    column_qy = 0.5 * (baseline.face_flux_y + np.roll(baseline.face_flux_y, 1, axis=0)) * G
    local_q = np.hypot(column_qx, column_qy)
    v_local = float(np.max(np.where(e > 0, local_q / np.where(e > 0, e, 1.0), 0.0)))
    e_mean = float(e.mean())
    ratio = positive("expected_flow_ratio", expected_flow_ratio)
    velocity = 1.5 * v_local * ratio if velocity_scale is None else positive("velocity_scale", velocity_scale)
    scales = FlowScales(velocity=velocity, length=e_mean, body_force=force)
    c0_morris = morris_sound_speed(scales, nu, numerics.density_variation)
    pressure_range = float(np.ptp(baseline.pressure)) * G
    c0_pressure = math.sqrt(pressure_range / (density * numerics.density_variation))
    if c0_pressure > c0_morris:
        fluid = FluidParams(density=density, viscosity=viscosity, sound_speed=c0_pressure)
    params = resolve(fluid, numerics, scales, body_force=(force, 0.0, 0.0), periodic=periodic_box(domain))
    report = domain.contact
    full_info = {
        "n_across": n_across, "length": surfaces.Lx, "width": surfaces.Ly, "columns": [int(e.shape[1]), int(e.shape[0])],
        "mean_aperture": e_mean, "std_aperture": float(e.std()), "relative_std_as_used": float(e.std()) / e_mean,
        "min_aperture": float(e[e > 0].min()), "max_aperture": float(e.max()),
        "contact": report.summary() if report is not None else None,
        "contact_area_fraction": report.area_fraction if report is not None else 0.0,
        "driving": driving, "body_force": force, "pressure_gradient_equivalent": G,
        "kinematic_viscosity": nu, "density": density,
        "reynolds_hydraulic_aperture": baseline.hydraulic_aperture, "reynolds_flow_rate": q_reynolds,
        "reynolds_number_reynolds_eq": q_reynolds / nu,
        "zimmerman_bodvarsson_aperture": zimmerman_bodvarsson_aperture(e),
        "parallel_plate_aperture": parallel_plate_aperture(e),
        "sound_speed": params.sound_speed, "sound_speed_morris": c0_morris, "pressure_range_reynolds": pressure_range,
    }
    full_info.update(info)
    surfaces_out = [(f"{which} surface", *domain.surface(which).triangles()) for which in ("lower", "upper")]
    full_info["initial_flow"] = initial_flow
    full_info["expected_flow_ratio"] = ratio
    velocity = ratio * local_cubic_law_velocity(domain, column_qx, column_qy) if initial_flow == "reynolds" else None
    return case_from_domain3d(domain, params, name, full_info, surfaces=surfaces_out, velocity=velocity)


def rough_fracture(n_across: int = 12, mean_aperture: float = 2.0e-4, relative_std: float = 0.2,
                   hurst: float = 0.8, mismatch_wavelength: float | None = None,
                   cutoff_wavelength: float | None = None, length: float = 1.0e-3,
                   width: float | None = None, seed: int = 0, surface_cells: int = 128,
                   reynolds: float | None = None, gradient: float | None = None, body_force: float | None = None,
                   contact: str = "clip", initial_flow: str = "rest", velocity_scale: float | None = None,
                   expected_flow_ratio: float = 1.0,
                   viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER, scheme: str = "default",
                   **numerics_kwargs):
    """Flow along x through a self-affine rough fracture periodic in x and y: Brown (1995)'s two
    walls, matched above the mismatch wavelength, with the mean aperture and sigma_e / <e>
    exact on the generator's grid; driven to the Reynolds number Re = q / nu that the Reynolds
    equation gives for the body force (or by a hydraulic gradient or a body force). The case
    carries the Reynolds equation's, Zimmerman-Bodvarsson's and the parallel-plate hydraulic
    apertures of its aperture field.

    Arguments:
        n_across: particles across the mean aperture, integer >= 4
        mean_aperture: mean aperture <e> [m], > 0
        relative_std: sigma_e / <e> of the aperture [-], >= 0
        hurst: Hurst exponent H of the walls [-], > 0 (rock fractures 0.5-1; at most 1)
        mismatch_wavelength: the walls are independent below it, matched above [m], > 0 (None: length / 2)
        cutoff_wavelength: no roughness below this wavelength [m], >= 0 (None: the mean aperture; 0: none)
        length: periodic length along x [m], > 0
        width: periodic length along y [m], > 0 (None: the length)
        seed: random seed of the walls, integer >= 0
        surface_cells: generator cells along x, integer >= 8
        reynolds: Re = q / nu of the driving by the Reynolds equation [-], > 0 (None: 1 unless gradient or body_force)
        gradient: hydraulic gradient J, F = g J [-], > 0 (None: not this driving)
        body_force: driving acceleration along x [m/s^2], > 0 (None: not this driving)
        contact: columns narrower than 4 dx, one of clip, obstacle, error
        initial_flow: the fluid at t = 0, one of rest, reynolds (the local cubic law's field)
        velocity_scale: the largest speed expected, for the sound speed [m/s], > 0 (None: from the Reynolds equation)
        expected_flow_ratio: the flow expected, as a fraction of the Reynolds equation's at this driving [-], > 0:
            scales the local cubic law's start and the sound speed's velocity (a fracture whose measured
            permeability is known to be below the Reynolds equation's)
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    width = length if width is None else width
    positive("length", length)
    positive("width", width)
    positive("mean_aperture", mean_aperture)
    if isinstance(hurst, bool) or not isinstance(hurst, (int, float)) or not 0.0 < hurst <= 1.0:
        raise ParameterError(f"hurst must be in (0, 1] (rock fractures: 0.5-1), got {hurst!r}")
    if isinstance(surface_cells, bool) or not isinstance(surface_cells, int) or surface_cells < 8:
        raise ParameterError(f"surface_cells must be an integer >= 8, got {surface_cells!r}")
    ny_s = max(2, round(surface_cells * width / length))
    mismatch = length / 2.0 if mismatch_wavelength is None else positive("mismatch_wavelength", mismatch_wavelength)
    cutoff = mean_aperture if cutoff_wavelength is None else cutoff_wavelength
    if isinstance(cutoff, bool) or not isinstance(cutoff, (int, float)) or not (cutoff >= 0 and math.isfinite(cutoff)):
        raise ParameterError(f"cutoff_wavelength must be a number >= 0 [m] (0: none), got {cutoff_wavelength!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
    surfaces = from_geometry(geometry.rough_fracture, surface_cells, ny_s, length, width, hurst=hurst,
                             mean_aperture=mean_aperture, relative_std=relative_std,
                             mismatch_wavelength=mismatch, seed=seed, cutoff_wavelength=cutoff or None)
    if reynolds is None and gradient is None and body_force is None:
        reynolds = 1.0
    info = {"generator": {"hurst": hurst, "mean_aperture": mean_aperture, "relative_std": relative_std,
                          "mismatch_wavelength": mismatch, "cutoff_wavelength": cutoff, "seed": seed,
                          "surface_cells": [surface_cells, ny_s]},
            "reynolds_target": reynolds}
    fine = solve_reynolds(surfaces.aperture, surfaces.lower.spacing, 1.0, 1.0)
    info["reynolds_hydraulic_aperture_surface_grid"] = fine.hydraulic_aperture
    return fracture_case(surfaces, "rough_fracture", n_across, reynolds, gradient, body_force, contact,
                         viscosity, density, scheme, numerics_kwargs, info, initial_flow=initial_flow,
                         velocity_scale=velocity_scale, expected_flow_ratio=expected_flow_ratio)


def fracture_from_maps(lower: str = "", upper: str = "", fluid_mesh: str = "", spacing: float | None = None,
                       length: float | None = None, width: float | None = None, z_scale: float = 1.0,
                       mesh_cells: int = 128, n_across: int = 12, dx: float | None = None,
                       reynolds: float | None = None, gradient: float | None = None, body_force: float | None = None,
                       contact: str = "clip", initial_flow: str = "rest", velocity_scale: float | None = None,
                       expected_flow_ratio: float = 1.0,
                       viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER, scheme: str = "default",
                       **numerics_kwargs):
    """Flow along x through a fracture whose walls are two height maps (files: .npy, CSV or text
    grids, grayscale images), or whose fluid volume is a closed mesh file, periodic in x and y;
    driven as rough_fracture. Relative paths in a case file are taken from its folder.

    Arguments:
        lower: the lower wall's height map (a file)
        upper: the upper wall's height map (a file)
        fluid_mesh: a closed mesh of the fluid volume instead of the two maps (a file)
        spacing: grid step of the maps [m], > 0 (None: from length and width)
        length: periodic length along x [m], > 0 (None: the maps' spacing times their columns)
        width: periodic length along y [m], > 0 (None: the maps' spacing times their rows)
        z_scale: the maps' heights times this are metres [m], > 0
        mesh_cells: cells along x the mesh is sampled on, integer >= 8
        n_across: particles across the mean aperture, integer >= 4
        dx: particle spacing [m], > 0 (None: the mean aperture / n_across, so that the length is whole dx)
        reynolds: Re = q / nu of the driving by the Reynolds equation [-], > 0 (None: 1 unless gradient or body_force)
        gradient: hydraulic gradient J, F = g J [-], > 0 (None: not this driving)
        body_force: driving acceleration along x [m/s^2], > 0 (None: not this driving)
        contact: columns narrower than 4 dx, one of clip, obstacle, error
        initial_flow: the fluid at t = 0, one of rest, reynolds (the local cubic law's field)
        velocity_scale: the largest speed expected, for the sound speed [m/s], > 0 (None: from the Reynolds equation)
        expected_flow_ratio: the flow expected, as a fraction of the Reynolds equation's at this driving [-], > 0:
            scales the local cubic law's start and the sound speed's velocity (a fracture whose measured
            permeability is known to be below the Reynolds equation's)
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    if fluid_mesh and (lower or upper):
        raise ParameterError("give the height maps lower and upper, or fluid_mesh, not both")
    for name, value in (("spacing", spacing), ("length", length), ("width", width)):
        if value is not None:
            positive(name, value)
    positive("z_scale", z_scale)
    if isinstance(mesh_cells, bool) or not isinstance(mesh_cells, int) or mesh_cells < 8:
        raise ParameterError(f"mesh_cells must be an integer >= 8, got {mesh_cells!r}")
    if fluid_mesh:
        if length is None or width is None:
            raise ParameterError(f"fluid_mesh {fluid_mesh}: give length and width, the periods [m]")
        ny = max(2, round(mesh_cells * width / length))
        surfaces = from_geometry(geometry.surfaces_from_fluid_mesh, fluid_mesh, mesh_cells, ny, length, width,
                                 name=str(fluid_mesh))
    else:
        if not (lower and upper):
            raise ParameterError("fracture_from_maps needs the height maps lower and upper (files), or fluid_mesh")
        maps = [from_geometry(geometry.load_height_map, path, Lx=length, Ly=width,
                              spacing=None if spacing is None else (spacing, spacing), z_scale=z_scale,
                              name=f"{which} surface ({path})")
                for which, path in (("lower", lower), ("upper", upper))]
        surfaces = from_geometry(geometry.FractureSurfaces, *maps, name="fracture_from_maps")
    if reynolds is None and gradient is None and body_force is None:
        reynolds = 1.0
    info = {"maps": {"lower": lower, "upper": upper, "fluid_mesh": fluid_mesh, "z_scale": z_scale},
            "reynolds_target": reynolds}
    return fracture_case(surfaces, "fracture_from_maps", n_across, reynolds, gradient, body_force, contact,
                         viscosity, density, scheme, numerics_kwargs, info, dx=dx, initial_flow=initial_flow,
                         velocity_scale=velocity_scale, expected_flow_ratio=expected_flow_ratio)
