"""Analytic reference solutions for validating the SPH solver.

Everything is in SI units. Nothing here imports Warp or other ``warpsph`` modules,
so the references can be used (and tested) without a GPU.

Contents
--------
* Start-up plane Poiseuille and Couette flow (Morris, Fox & Zhu 1997, J. Comput.
  Phys. 136, eqs. 21-22): :func:`poiseuille_velocity`, :func:`couette_velocity`,
  :func:`steady_time`.
* Cubic law for flow between parallel plates (paper eqs. 15-16):
  :func:`cubic_law_flow_rate`, :func:`cubic_law_mean_velocity`,
  :func:`hydraulic_aperture`, :func:`body_force_for_gradient`,
  :func:`reynolds_number`.
* A small network of cubic-law branches, the cubic-law counterpart of a fracture
  intersection: :class:`FractureNetwork`, :class:`NetworkSolution`,
  :func:`intersection_network`.

Conventions: 2D flow, quantities per unit depth (out of plane). The hydraulic
gradient ``gradient`` is the head *drop* per unit length along the flow (m/m,
dimensionless, positive for flow in +x), so the equivalent body force is
``g * gradient`` (m/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass, field


import numpy as np

__all__ = [
    "poiseuille_velocity",
    "couette_velocity",
    "steady_time",
    "cubic_law_flow_rate",
    "cubic_law_mean_velocity",
    "hydraulic_aperture",
    "body_force_for_gradient",
    "reynolds_number",
    "FractureNetwork",
    "NetworkSolution",
    "intersection_network",
    "RHO_WATER",
    "MU_WATER",
    "G",
]

#: Density of water used by the paper (kg/m^3).
RHO_WATER = 1000.0
#: Dynamic viscosity of water used by the paper (Pa s).
MU_WATER = 1.0e-3
#: Gravitational acceleration used by the paper (m/s^2).
G = 9.8


# --------------------------------------------------------------------------- #
# Start-up channel flows
# --------------------------------------------------------------------------- #
def _check_common(t, nu, gap, n_terms):
    if nu <= 0 or gap <= 0:
        raise ValueError(f"nu and gap must be positive (got nu={nu}, gap={gap})")
    if n_terms < 1:
        raise ValueError(f"n_terms must be >= 1 (got {n_terms})")
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("t must be >= 0")
    return t


def poiseuille_velocity(y, t, body_force, nu, gap, n_terms=200):
    """Start-up plane Poiseuille flow (Morris, Fox & Zhu 1997, eq. 21).

    Fluid at rest between stationary plates at ``y = 0`` and ``y = gap`` is driven
    from ``t = 0`` by a uniform body force ``body_force`` along x::

        u(y,t) = F/(2 nu) y (gap - y)
                 - sum_{n>=0} 4 F gap^2 / (nu pi^3 (2n+1)^3)
                   sin(pi y (2n+1)/gap) exp(-(2n+1)^2 pi^2 nu t / gap^2)

    Parameters
    ----------
    y : array_like, shape (...)
        Wall-normal coordinates (m), normally in ``[0, gap]``.
    t : float or array_like broadcastable with ``y``
        Time since start (s), ``>= 0``. ``np.inf`` gives the steady parabola.
    body_force : float
        Body force per unit mass F (m/s^2).
    nu : float
        Kinematic viscosity (m^2/s).
    gap : float
        Plate separation (m).
    n_terms : int
        Number of series terms (odd modes n = 0 .. n_terms-1).

    Returns
    -------
    numpy.ndarray, shape broadcast(y, t)
        Streamwise velocity u (m/s).
    """
    t = _check_common(t, nu, gap, n_terms)
    y = np.asarray(y, dtype=float)
    y, t = np.broadcast_arrays(y, t)
    steady = body_force / (2.0 * nu) * y * (gap - y)
    k = 2.0 * np.arange(n_terms) + 1.0  # odd wavenumbers, last axis
    yy = y[..., None]
    tt = t[..., None]
    amp = 4.0 * body_force * gap**2 / (nu * np.pi**3 * k**3)
    # exp(-inf) = 0 makes t = inf return the steady profile exactly.
    decay = np.exp(-(k**2) * np.pi**2 * nu * tt / gap**2)
    series = np.sum(amp * np.sin(np.pi * yy * k / gap) * decay, axis=-1)
    return steady - series


def couette_velocity(y, t, plate_velocity, nu, gap, n_terms=200):
    """Start-up plane Couette flow (Morris, Fox & Zhu 1997, eq. 22).

    The upper plate (``y = gap``) moves at ``plate_velocity`` V0 along x from
    ``t = 0``; the lower plate (``y = 0``) is fixed; the fluid starts at rest::

        u(y,t) = V0 y/gap
                 + sum_{n>=1} 2 V0/(n pi) (-1)^n sin(n pi y/gap) exp(-n^2 pi^2 nu t/gap^2)

    At ``t = 0`` the series converges slowly (terms ~ 1/n, Gibbs overshoot near
    the moving plate), so use many terms if you evaluate very early times.

    Parameters
    ----------
    y : array_like, shape (...)
        Wall-normal coordinates (m), normally in ``[0, gap]``.
    t : float or array_like broadcastable with ``y``
        Time since start (s), ``>= 0``; ``np.inf`` gives the linear profile.
    plate_velocity : float
        Upper plate velocity V0 (m/s).
    nu : float
        Kinematic viscosity (m^2/s).
    gap : float
        Plate separation (m).
    n_terms : int
        Number of series terms (n = 1 .. n_terms).

    Returns
    -------
    numpy.ndarray, shape broadcast(y, t)
        Streamwise velocity u (m/s).
    """
    t = _check_common(t, nu, gap, n_terms)
    y = np.asarray(y, dtype=float)
    y, t = np.broadcast_arrays(y, t)
    steady = plate_velocity * y / gap
    n = np.arange(1, n_terms + 1, dtype=float)
    yy = y[..., None]
    tt = t[..., None]
    sign = np.where(n % 2 == 0, 1.0, -1.0)  # (-1)^n
    amp = 2.0 * plate_velocity / (n * np.pi) * sign
    decay = np.exp(-(n**2) * np.pi**2 * nu * tt / gap**2)
    series = np.sum(amp * np.sin(n * np.pi * yy / gap) * decay, axis=-1)
    return steady + series


def steady_time(kind, nu, gap, tol=1e-3):
    """Time (s) after which a start-up channel flow counts as steady.

    Returns the time at which the amplitude of the slowest-decaying transient mode
    has fallen to ``tol`` times the maximum steady velocity. Faster modes decay at
    least 4x (Couette) or 9x (Poiseuille) faster in the exponent, so at that time
    the whole transient is within about ``tol`` of steady.

    * Poiseuille: slowest amplitude ``4 F gap^2/(nu pi^3)``, steady maximum
      ``F gap^2/(8 nu)`` -> ``t = gap^2/(pi^2 nu) ln(32/(pi^3 tol))``.
    * Couette: slowest amplitude ``2 V0/pi``, steady maximum ``V0`` ->
      ``t = gap^2/(pi^2 nu) ln(2/(pi tol))``.

    Parameters
    ----------
    kind : {"poiseuille", "couette"}
    nu : float
        Kinematic viscosity (m^2/s).
    gap : float
        Plate separation (m).
    tol : float
        Relative tolerance, ``0 < tol``.

    Returns
    -------
    float
        Time (s), ``>= 0``.
    """
    if nu <= 0 or gap <= 0:
        raise ValueError(f"nu and gap must be positive (got nu={nu}, gap={gap})")
    if tol <= 0:
        raise ValueError(f"tol must be positive (got {tol})")
    kind = str(kind).lower()
    if kind == "poiseuille":
        ratio = 32.0 / np.pi**3
    elif kind == "couette":
        ratio = 2.0 / np.pi
    else:
        raise ValueError(f"kind must be 'poiseuille' or 'couette' (got {kind!r})")
    tau = gap**2 / (np.pi**2 * nu)  # e-folding time of the slowest mode
    return float(max(0.0, tau * np.log(ratio / tol)))


# --------------------------------------------------------------------------- #
# Cubic law
# --------------------------------------------------------------------------- #
def cubic_law_flow_rate(aperture, gradient, rho=RHO_WATER, mu=MU_WATER, g=G):
    """Cubic-law flow rate per unit depth (paper eq. 15).

    ``q = g rho e^3 / (12 mu) * dh/dx``

    Parameters
    ----------
    aperture : float or array_like
        Aperture e (m).
    gradient : float or array_like
        Hydraulic gradient dh/dx, head drop per unit length (m/m).
    rho : float
        Fluid density (kg/m^3).
    mu : float
        Dynamic viscosity (Pa s).
    g : float
        Gravitational acceleration (m/s^2).

    Returns
    -------
    float or numpy.ndarray
        Flow rate per unit depth q (m^2/s).
    """
    e = np.asarray(aperture, dtype=float)
    out = g * rho * e**3 / (12.0 * mu) * np.asarray(gradient, dtype=float)
    return out if out.ndim else float(out)


def cubic_law_mean_velocity(aperture, gradient, rho=RHO_WATER, mu=MU_WATER, g=G):
    """Mean velocity over the aperture from the cubic law (paper eq. 16), ``q/e`` (m/s).

    Same parameters as :func:`cubic_law_flow_rate`; equals
    ``g rho e^2/(12 mu) dh/dx``.
    """
    e = np.asarray(aperture, dtype=float)
    out = g * rho * e**2 / (12.0 * mu) * np.asarray(gradient, dtype=float)
    return out if out.ndim else float(out)


def hydraulic_aperture(flow_rate, gradient, rho=RHO_WATER, mu=MU_WATER, g=G):
    """Hydraulic aperture e_h (m): the parallel-plate aperture that carries ``flow_rate``.

    ``e_h = (12 mu q / (rho g dh/dx))^(1/3)``

    Parameters
    ----------
    flow_rate : float or array_like
        Flow rate per unit depth q (m^2/s).
    gradient : float or array_like
        Hydraulic gradient dh/dx (m/m), non-zero.
    rho, mu, g : float
        Density (kg/m^3), dynamic viscosity (Pa s), gravity (m/s^2).
    """
    q = np.asarray(flow_rate, dtype=float)
    out = np.cbrt(12.0 * mu * q / (rho * g * np.asarray(gradient, dtype=float)))
    return out if out.ndim else float(out)


def body_force_for_gradient(gradient, g=G):
    """Body force per unit mass (m/s^2) equivalent to a hydraulic gradient: ``g dh/dx``."""
    out = g * np.asarray(gradient, dtype=float)
    return out if out.ndim else float(out)


def reynolds_number(mean_velocity, width, nu):
    """Reynolds number ``Re = v w / nu`` (dimensionless).

    Parameters
    ----------
    mean_velocity : float or array_like
        Mean velocity v (m/s).
    width : float
        Characteristic width, e.g. aperture (m).
    nu : float
        Kinematic viscosity (m^2/s).
    """
    out = np.asarray(mean_velocity, dtype=float) * width / nu
    return out if out.ndim else float(out)


# --------------------------------------------------------------------------- #
# Cubic-law fracture network
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class _Branch:
    name: str
    a: str
    b: str
    aperture: float  # m
    length: float  # m


@dataclass
class NetworkSolution:
    """Solved state of a :class:`FractureNetwork`.

    Attributes
    ----------
    pressure : dict[str, float]
        Pressure at each node (Pa).
    head : dict[str, float]
        Hydraulic head ``p/(rho g)`` at each node (m) (horizontal network, no
        elevation term).
    flow : dict[str, float]
        Flow rate per unit depth in each branch (m^2/s), positive from the
        branch's node ``a`` to node ``b``.
    boundary_flow : dict[str, float]
        Net flow *into* the network at each boundary node (m^2/s); negative at
        outlets.
    """

    network: "FractureNetwork"
    pressure: dict
    head: dict
    flow: dict
    boundary_flow: dict = field(default_factory=dict)

    def branch_outflow(self, branch):
        """Flow (m^2/s) leaving through ``branch`` towards its boundary node.

        For a branch with exactly one boundary (end) node, the flow directed
        towards that node; positive when fluid leaves the network there.
        """
        br = self.network._branches[branch]
        ends = [n for n in (br.a, br.b) if n in self.network._bc]
        if len(ends) != 1:
            raise ValueError(f"branch {branch!r} must have exactly one boundary node")
        q = self.flow[branch]
        return q if ends[0] == br.b else -q

    def outlet_branches(self):
        """Names of branches through which fluid leaves the network (outflow > 0)."""
        out = []
        for name, br in self.network._branches.items():
            ends = [n for n in (br.a, br.b) if n in self.network._bc]
            if len(ends) == 1 and self.branch_outflow(name) > 0:
                out.append(name)
        return out

    def outflow_shares(self):
        """Share of the total outflow through each outlet branch.

        Returns
        -------
        dict[str, float]
            Branch name -> fraction (dimensionless, sums to 1) of the total flow
            that leaves through it.
        """
        outs = {name: self.branch_outflow(name) for name in self.outlet_branches()}
        total = sum(outs.values())
        if total <= 0:
            raise ValueError("no outflow in this network")
        return {name: q / total for name, q in outs.items()}

    def pressure_drop(self, from_node=None, to_node=None):
        """Pressure difference ``p(from_node) - p(to_node)`` (Pa).

        Defaults: ``from_node`` is the node with the highest pressure and
        ``to_node`` the one with the lowest, i.e. the overall drop from the
        most loaded inlet to the outlet.
        """
        if from_node is None:
            from_node = max(self.pressure, key=self.pressure.get)
        if to_node is None:
            to_node = min(self.pressure, key=self.pressure.get)
        return self.pressure[from_node] - self.pressure[to_node]

    def head_drop(self, from_node=None, to_node=None):
        """Head difference (m); see :meth:`pressure_drop`."""
        net = self.network
        return self.pressure_drop(from_node, to_node) / (net.rho * net.g)

    def mass_balance_residual(self):
        """Per-node imbalance (m^2/s): inflow from branches + boundary inflow.

        Zero (to round-off) at every node for a correct solution.
        """
        res = {n: self.boundary_flow.get(n, 0.0) for n in self.network.nodes}
        for name, br in self.network._branches.items():
            res[br.a] -= self.flow[name]
            res[br.b] += self.flow[name]
        return res


class FractureNetwork:
    """Network of parallel-plate branches obeying the cubic law (per unit depth).

    Each branch joins two nodes and has aperture e (m) and length l (m). Its
    conductance is ``C_p = e^3 / (12 mu l)`` in pressure form (m^2/(s Pa)),
    ``q = C_p (p_a - p_b)``, or ``C = rho g e^3/(12 mu l)`` in head form (m/s),
    ``q = C (H_a - H_b)``. Nodes carry either a prescribed pressure/head or a
    prescribed external inflow (m^2/s; default 0, an internal junction). Solving
    enforces flow balance at every node without a prescribed pressure.

    Parameters
    ----------
    rho : float
        Density (kg/m^3).
    mu : float
        Dynamic viscosity (Pa s).
    g : float
        Gravity (m/s^2), used only to convert pressure to head.
    """

    def __init__(self, rho=RHO_WATER, mu=MU_WATER, g=G):
        self.rho = float(rho)
        self.mu = float(mu)
        self.g = float(g)
        self.nodes: list[str] = []
        self._branches: dict[str, _Branch] = {}
        self._bc: dict[str, tuple[str, float]] = {}  # node -> ("pressure"|"inflow", value)

    # construction ------------------------------------------------------ #
    def add_node(self, name):
        """Add a node (no-op if it exists). Returns ``self``."""
        if name not in self.nodes:
            self.nodes.append(name)
        return self

    def add_branch(self, name, a, b, aperture, length):
        """Add branch ``name`` from node ``a`` to node ``b``.

        ``aperture`` e (m) and ``length`` l (m) must be positive. Nodes are created
        if needed. Returns ``self``.
        """
        if name in self._branches:
            raise ValueError(f"branch {name!r} already exists")
        if a == b:
            raise ValueError("a branch must join two different nodes")
        if aperture <= 0 or length <= 0:
            raise ValueError(f"aperture and length must be positive (branch {name!r})")
        self.add_node(a)
        self.add_node(b)
        self._branches[name] = _Branch(name, a, b, float(aperture), float(length))
        return self

    def set_pressure(self, node, pressure):
        """Prescribe pressure (Pa) at ``node``. Returns ``self``."""
        self._require_node(node)
        self._bc[node] = ("pressure", float(pressure))
        return self

    def set_head(self, node, head):
        """Prescribe hydraulic head (m) at ``node`` (stored as ``p = rho g H``)."""
        return self.set_pressure(node, head * self.rho * self.g)

    def set_inflow(self, node, rate):
        """Prescribe external inflow rate (m^2/s, negative = extraction) at ``node``."""
        self._require_node(node)
        self._bc[node] = ("inflow", float(rate))
        return self

    def _require_node(self, node):
        if node not in self.nodes:
            raise KeyError(f"unknown node {node!r}")

    # properties -------------------------------------------------------- #
    @property
    def branches(self):
        """Branch names, in insertion order."""
        return list(self._branches)

    def conductance(self, branch, form="pressure"):
        """Conductance of ``branch``.

        ``form="pressure"``: ``e^3/(12 mu l)`` (m^2/(s Pa)); ``form="head"``:
        ``rho g e^3/(12 mu l)`` (m/s).
        """
        br = self._branches[branch]
        cp = br.aperture**3 / (12.0 * self.mu * br.length)
        if form == "pressure":
            return cp
        if form == "head":
            return cp * self.rho * self.g
        raise ValueError(f"form must be 'pressure' or 'head' (got {form!r})")

    # solve ------------------------------------------------------------- #
    def solve(self):
        """Solve the node flow balance for pressures and branch flows.

        Builds the weighted graph Laplacian ``L p = s`` (s = prescribed inflows),
        eliminates the prescribed-pressure nodes and solves the rest with numpy.

        Returns
        -------
        NetworkSolution
        """
        if not self._branches:
            raise ValueError("network has no branches")
        fixed = [n for n in self.nodes if self._bc.get(n, ("", 0))[0] == "pressure"]
        if not fixed:
            raise ValueError("at least one node needs a prescribed pressure or head")
        idx = {n: i for i, n in enumerate(self.nodes)}
        m = len(self.nodes)
        lap = np.zeros((m, m))
        for name, br in self._branches.items():
            c = self.conductance(name)
            i, j = idx[br.a], idx[br.b]
            lap[i, i] += c
            lap[j, j] += c
            lap[i, j] -= c
            lap[j, i] -= c
        src = np.zeros(m)
        p = np.zeros(m)
        for n, (kind, val) in self._bc.items():
            if kind == "inflow":
                src[idx[n]] = val
            else:
                p[idx[n]] = val
        fi = np.array([idx[n] for n in fixed])
        free = np.array([i for i in range(m) if i not in set(fi.tolist())], dtype=int)
        if free.size:
            a = lap[np.ix_(free, free)]
            rhs = src[free] - lap[np.ix_(free, fi)] @ p[fi]
            try:
                p[free] = np.linalg.solve(a, rhs)
            except np.linalg.LinAlgError as exc:
                raise ValueError(
                    "singular network: some nodes are not connected to a prescribed-pressure node"
                ) from exc
        pressure = {n: float(p[idx[n]]) for n in self.nodes}
        flow = {
            name: self.conductance(name) * (pressure[br.a] - pressure[br.b])
            for name, br in self._branches.items()
        }
        # Boundary flow into the network: prescribed at inflow nodes, from the
        # balance (L p) at pressure nodes.
        lp = lap @ p
        boundary = {}
        for n, (kind, val) in self._bc.items():
            boundary[n] = val if kind == "inflow" else float(lp[idx[n]])
        head = {n: v / (self.rho * self.g) for n, v in pressure.items()}
        return NetworkSolution(self, pressure, head, flow, boundary)


_ARMS = ("left", "right", "up", "down")


def intersection_network(
    width,
    branch_length,
    inflows,
    outlets=None,
    branch_apertures=None,
    rho=RHO_WATER,
    mu=MU_WATER,
    g=G,
):
    """Cubic-law model of a 4-branch cross intersection.

    Nodes ``"center"``, ``"left"``, ``"right"``, ``"up"``, ``"down"``; branches are
    named after their outer node and run from ``"center"`` to it (so a positive
    branch flow points outwards).

    Parameters
    ----------
    width : float
        Default aperture of every branch (m).
    branch_length : float
        Length of every branch from the centre to its end (m).
    inflows : Mapping[str, float]
        Arm -> prescribed inflow rate per unit depth at its end (m^2/s), e.g.
        ``{"left": q, "down": q}``.
    outlets : Mapping[str, float], optional
        Arm -> prescribed pressure at its end (Pa); default
        ``{"right": 0.0, "up": 0.0}``. Arms in neither mapping are dead ends.
    branch_apertures : Mapping[str, float], optional
        Arm -> aperture (m) overriding ``width``.
    rho, mu, g : float
        Density (kg/m^3), viscosity (Pa s), gravity (m/s^2).

    Returns
    -------
    FractureNetwork
        Unsolved; call ``.solve()``.
    """
    outlets = {"right": 0.0, "up": 0.0} if outlets is None else dict(outlets)
    inflows = dict(inflows)
    apertures = dict(branch_apertures or {})
    for arm in list(inflows) + list(outlets) + list(apertures):
        if arm not in _ARMS:
            raise ValueError(f"unknown arm {arm!r}; expected one of {_ARMS}")
    both = set(inflows) & set(outlets)
    if both:
        raise ValueError(f"arms {sorted(both)} have both an inflow and an outlet pressure")
    net = FractureNetwork(rho=rho, mu=mu, g=g)
    net.add_node("center")
    for arm in _ARMS:
        net.add_branch(arm, "center", arm, apertures.get(arm, width), branch_length)
    for arm, q in inflows.items():
        net.set_inflow(arm, q)
    for arm, pval in outlets.items():
        net.set_pressure(arm, pval)
    return net
