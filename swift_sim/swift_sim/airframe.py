"""SWIFT VTOL airframe parameters: the one place where the physical numbers live.

Geometry, mass and inertia come from the paper's Table 1 (with the reference-area correction of
``AIRFRAME_NOTES.md``: S = b x MAC = 0.75 m^2, since 0.36 m^2 would need CL = 1.98 at cruise).
The paper's DATCOM coefficients are not published, so the aerodynamic model is the Beard and
McLain form (R. W. Beard, T. W. McLain, *Small Unmanned Aircraft*, Princeton 2012, ch. 4) with a
coefficient set adapted to SWIFT:

* lift curve and zero-lift angle from the NACA 6412 section at Re ~ 3e5 corrected to AR 7.8
  (CL_alpha ~ 4.7 /rad, alpha_0L ~ -6.2 deg so CL_0 = 4.7 x 0.108 ~ 0.51); the stall blend
  (M = 50) is centred at 0.26 rad so that CL peaks at the finite wing's CL_max ~ 1.4 near
  12 deg (stall speed 12.4 m/s): with the blend centred at 0.2 rad, as a first reading of the
  notes suggests, the sigmoid already cuts CL_max to 1.13 at 8.7 deg;
* tail-dependent derivatives (C_m_alpha, C_m_q, C_m_de, C_L_q, C_L_de) from the tail volume
  ratio V_H = S_t l_t / (S c) = 0.152 x 0.70 / (0.75 x 0.31) = 0.46 with the tail's lift slope
  a_t ~ 3.8 /rad (AR_t 3.8), downwash 0.38, elevator effectiveness tau ~ 0.45:
  C_m_alpha = -a_t V_H (1 - de/da) ~ -1.1, C_m_q = -2 a_t V_H l_t/c ~ -7.9,
  C_m_de = -a_t V_H tau ~ -0.8, C_L_de = a_t (S_t/S) tau ~ 0.35 (0.3 with tail efficiency);
* C_m_0 sets the trim: it stands for the wing's camber moment plus the unknown tail incidence,
  and is chosen so that the open-loop trim elevator at 15 m/s is close to the paper's +1.476 deg
  (the paper's only published trim figure), since an LOE acts on that trim deflection;
* lateral-directional derivatives from the Aerosonde set of randybeard/mavsim_public
  (mavsim_python/parameters/aerosonde_parameters.py), except C_n_p, taken with the sign of
  strip theory (adverse yaw, C_n_p ~ -CL/8 < 0; copies of that file differ in its sign);
  C_l_da 0.17 agrees with the Ultra Stick 25e's 0.1646 per aileron (UASLab OpenFlight);
* propeller: the first-edition Beard and McLain model T = 0.5 rho S_prop C_prop ((k dt)^2 - V^2)
  with k_motor scaled from 80 to 25 so that a 10 kg SWIFT cruises at 15 m/s near 2/3 throttle.

Sign conventions (Beard and McLain): body axes FRD; positive elevator = trailing edge down
(nose-down moment, C_m_de < 0); positive aileron gives positive (right-wing-down) roll moment;
positive rudder gives negative (nose-left) yaw moment. Angles in rad, SI units throughout.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from swift_msgs_py.names import ACTUATOR_NAMES

GRAVITY_MPS2 = 9.81

#: Control inputs, in the order used by every array of the simulator (the graph's joint names).
SURFACES: tuple[str, ...] = ACTUATOR_NAMES
ELEVATOR, AILERON, RUDDER, THROTTLE = range(4)


class Airframe(NamedTuple):
    """Physical parameters of the aircraft (SI units, angles in rad).

    A ``NamedTuple`` of floats so that the compiled dynamics kernel receives it as one
    argument with named fields; ``SWIFT._replace(...)`` makes a variant.
    """

    # Mass properties (paper Table 1)
    mass_kg: float = 10.0
    Jx_kgm2: float = 1.25
    Jy_kgm2: float = 1.01
    Jz_kgm2: float = 2.24
    Jxz_kgm2: float = 0.084
    # Geometry (Table 1; S = b x MAC, see module docstring)
    S_m2: float = 0.75
    b_m: float = 2.42
    c_m: float = 0.31
    # Atmosphere: ISA sea level (a few hundred metres change the density by < 4 %)
    rho_kgpm3: float = 1.225
    gravity_mps2: float = GRAVITY_MPS2
    # Longitudinal aerodynamics
    C_L_0: float = 0.51
    C_L_alpha: float = 4.7
    C_L_q: float = 3.5
    C_L_de: float = 0.3
    C_D_p: float = 0.03
    C_D_q: float = 0.0
    C_D_de: float = 0.0135
    C_D_beta2: float = 0.3
    oswald_e: float = 0.9
    C_m_0: float = 0.121
    C_m_alpha: float = -1.1
    C_m_q: float = -7.9
    C_m_de: float = -0.8
    stall_M: float = 50.0
    stall_alpha0_rad: float = 0.26  # blend centre; CL peaks at 1.39 near 11.9 deg
    # Lateral-directional aerodynamics (Aerosonde, see module docstring)
    C_Y_0: float = 0.0
    C_Y_beta: float = -0.98
    C_Y_p: float = 0.0
    C_Y_r: float = 0.0
    C_Y_da: float = 0.075
    C_Y_dr: float = 0.19
    C_l_0: float = 0.0
    C_l_beta: float = -0.13
    C_l_p: float = -0.51
    C_l_r: float = 0.25
    C_l_da: float = 0.17
    C_l_dr: float = 0.0024
    C_n_0: float = 0.0
    C_n_beta: float = 0.073
    C_n_p: float = -0.069
    C_n_r: float = -0.095
    C_n_da: float = -0.011
    C_n_dr: float = -0.069
    # Propulsion (thrust along body x through the centre of gravity: no thrust moment)
    S_prop_m2: float = 0.2027
    C_prop: float = 1.0
    k_motor_mps: float = 25.0
    # Actuators: first-order servo lag, rate and position limits
    servo_tau_s: float = 0.05
    servo_rate_radps: float = 5.24  # 300 deg/s
    surface_limit_rad: float = 0.4363  # 25 deg
    throttle_tau_s: float = 0.1
    throttle_rate_ps: float = 2.0

    @property
    def aspect_ratio(self) -> float:
        """Wing aspect ratio b^2 / S."""
        return self.b_m**2 / self.S_m2

    def stall_speed_mps(self, cl_max: float = 1.4) -> float:
        """Level-flight stall speed for a given maximum lift coefficient."""
        return float(
            np.sqrt(2 * self.mass_kg * self.gravity_mps2 / (self.rho_kgpm3 * self.S_m2 * cl_max))
        )

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper position limits of (elevator, aileron, rudder, throttle)."""
        lim = self.surface_limit_rad
        return np.array([-lim, -lim, -lim, 0.0]), np.array([lim, lim, lim, 1.0])


#: The SWIFT airframe used everywhere unless a caller passes another.
SWIFT = Airframe()
