"""NRL pectoral-fin UUV (REFERENCE B; the paper's sections 4-6): pure numpy/scipy physics, no FMI code.

- ``parameters``    vehicle, fin and water parameters (REFERENCE B4/B5 estimates) → ``NRLParameters``
- ``added_mass``    strip-theory added mass (eq. 4.2-4.4);  ``hull``  velocity loads (eq. 4.5)
- ``rigid_body``, ``hydrostatics``, ``kinematics``   M_RB and C_RB, g(η), J(η) (Fossen; REFERENCE B1)
- ``vehicle``       ``VehicleModel``: M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ, and the dive-plane reduction (eq. 5.1)
- ``fins``          the pectoral-fin force model (Fig. 7 fits, three force modes, eq. 4.8)
- ``trim``          operating points and Jacobians (eq. 5.2-5.4)
- ``depth_control`` the depth PID with pitch-rate feedback and its sampling schedule (section 6.4-6.5)
- ``linearise``     transfer functions (eq. 6.2-6.3), margins, the PID design
- ``reference``     the monolithic reference simulations (solve_ivp, stroke by stroke)
- ``report``        the numbers beside the paper (``tools/nrl_stability.py``)
- ``fmu_variables`` the FMU variable rows the NRL wrappers share
"""
