"""The default scheme: Morris et al. (1997)'s viscous term with dummy velocities extrapolated
from the fluid (Adami, Hu & Adams 2012), and particle shifting (A = 5; kernels/shifting.py).
Within 1% (L2) of the start-up series for Poiseuille and Couette flow at 40 across."""

from .base import Scheme


class DefaultScheme(Scheme):
    name = "default"
    description = "Morris viscosity, extrapolated dummy velocities, particle shifting A = 5"
    viscosity_model = "morris"
    wall_velocity = "extrapolated"
    shifting_coefficient = 5.0
    half_lists = True  # on the CPU each pair is evaluated once (kernels/rates_morris_pairs.py)
