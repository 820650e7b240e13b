"""A fracture of your own: two wall curves (files or point lists) and the port segments that
join them, through ``geometry.from_polylines``, as a warpsph Case (see :mod:`.domain_case`)."""

from __future__ import annotations

import math

import numpy as np

import geometry

from .. import exact
from ..case import Case
from ..errors import ParameterError
from .arguments import numerics_for, positive
from .domain_case import FractureCaseError, case_from_domain, check_choices, check_size, from_geometry, kernel_reach


def polyline_case(
    lower,
    upper,
    inlets,
    outlets,
    dx: float = 2.5e-5,
    inlet_velocity=None,
    gradient: float = 0.0,
    driving: str = "velocity",
    flow_axis=(1.0, 0.0),
    profile: str = "poiseuille",
    inflow_ramp_time: float = 0.0,
    scale: float = 1.0,
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """A fracture of your own from two wall curves and its inlet and outlet segments
    (geometry.from_polylines). A wall is a file (DXF or SVG through trimesh, or a .txt/.csv/.npy
    list of points x y; in a case file a relative path is taken from the case file's folder) or a
    list of points; each port segment joins an end of the lower wall to an end of the upper wall.
    examples/polyline_fracture.toml is one, with its wall files in examples/walls/.

    Arguments:
        lower: the lower wall: a file or a list of points (x, y) [m] (times scale)
        upper: the upper wall: a file or a list of points (x, y) [m] (times scale)
        inlets: inlet segments [[x0, y0], [x1, y1]], a list or a table name -> segment [m] (times scale)
        outlets: outlet segments, as inlets [m] (times scale)
        dx: particle spacing [m], > 0
        inlet_velocity: mean velocity of each inlet for driving "velocity" [m/s] (or a table name -> velocity)
        gradient: hydraulic gradient dh/dx along flow_axis for driving "body-force" [-]
        driving: what drives the flow, one of velocity, body-force
        flow_axis: direction of the body force for driving "body-force", a pair (x, y)
        profile: inlet velocity profile for driving "velocity", one of poiseuille, uniform
        inflow_ramp_time: the inlet velocities (driving velocity) rise from zero over this time [s], >= 0 (0: at once)
        scale: factor from the coordinates of the files and lists to metres [-], > 0
        density: reference density rho0 [kg/m^3], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("scale", scale)
    check_choices(driving, profile)
    if isinstance(gradient, bool) or not isinstance(gradient, (int, float)) or not math.isfinite(gradient) \
            or gradient < 0:
        raise ParameterError(f"gradient must be a number >= 0 (dh/dx along flow_axis), got {gradient!r}")
    try:
        axis = np.asarray(flow_axis, dtype=np.float64)
    except (TypeError, ValueError):
        axis = np.zeros(0)
    if isinstance(flow_axis, (str, bool)) or axis.shape != (2,) or not np.isfinite(axis).all() or not axis.any():
        raise ParameterError(f"flow_axis must be a direction (x, y): two finite numbers, not both 0; got {flow_axis!r}")
    numerics = numerics_for("polyline", scheme, dx, numerics_kwargs)

    def scaled(c):
        if isinstance(c, (str, bytes)) or hasattr(c, "__fspath__"):
            curves = from_geometry(geometry.load_wall_curves, c, scale=scale)
            if len(curves) != 1:
                raise FractureCaseError(f"wall file {c}: expected one curve, found {len(curves)}")
            return curves[0]
        if isinstance(c, geometry.WallCurve):
            return c
        return np.asarray(c, dtype=np.float64) * scale

    def segs(s, name):
        try:
            if isinstance(s, dict):
                return {k: np.asarray(v, dtype=np.float64) * scale for k, v in s.items()}
            return [np.asarray(v, dtype=np.float64) * scale for v in s]
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{name} must be segments [[x0, y0], [x1, y1]] (a list, or a table name -> "
                                 f"segment), got {s!r}") from exc

    walls = scaled(lower), scaled(upper)
    try:
        points = [np.asarray(w.points if isinstance(w, geometry.WallCurve) else w, dtype=np.float64) for w in walls]
    except (TypeError, ValueError):
        points = []  # not points: geometry names what is wrong
    if points and all(p.ndim == 2 and p.shape[0] >= 2 and p.shape[1] == 2 and np.isfinite(p).all() for p in points):
        both = np.vstack(points)
        check_size("polyline", float(np.prod(np.ptp(both, axis=0))),
                    sum(float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in points), numerics)
    dom = from_geometry(geometry.from_polylines, *walls, segs(inlets, "inlets"), segs(outlets, "outlets"), dx=dx,
                        **kernel_reach(numerics), name="polyline")
    sections = []
    for port in dom.ports:   # just inside each port, one support in
        shift = -port.outward * (numerics.support_radius + numerics.dx)
        sections.append((port.name, tuple(port.p0 + shift), tuple(port.p1 + shift), tuple(port.direction)))
    return case_from_domain(dom, numerics, "polyline", driving, inlet_velocity, gradient, flow_axis, profile,
                            density=density, viscosity=viscosity, sections=sections,
                            inflow_ramp_time=inflow_ramp_time, info={"mechanical_aperture": min(p.width for p in dom.ports)})


__all__ = ["polyline_case"]
