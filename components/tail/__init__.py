"""VCUUV robot-tuna tail (REFERENCE A): pure numpy/scipy physics, no FMI code.

- ``parameters``  link, water and geometry parameters (REFERENCE A4 estimates), ``DEFAULT_SPEED``
- ``rigid``       closed-form rigid chain dynamics H(q), ∂H/∂q, Coriolis, Christoffel, Jacobians (A1)
- ``lighthill``   discrete-linkage Lighthill loads Λ, Ω, Θ, thrust, power; continuous spine-wave model (A2)
- ``model``       ``TailModel``: the combined model (H + Λ) q̈ + c + Ω q̇ + Θ q = τ
- ``trajectory``  reference joint trajectory with a C² start-up ramp (A3)
- ``control``     Bryson/LQR gains and the computed-torque law (A3)
- ``sensor``      quantised, noisy joint angle and rate sensors (A3)
- ``disturbance`` caudal-fin lateral force mapped to joint torques (A3)
- ``reference``   monolithic simulation with held controller torque (the co-simulation yardstick)
- ``report``      the numbers beside REFERENCE.md (``tools/tail_report.py``)
- ``fmu_variables`` the FMU variable rows the tail's wrappers share (its physical parameters)

The free-swimming vehicle (README "VCUUV free swimming"):

- ``hull``        the hull's estimates, slender-body added mass, resistance; Kirchhoff's equations in momentum form
- ``swimming``    ``FreeSwimmingModel``: hull + tail in Kane's form (7 DOF), the recoil inertia for the controller
- ``heading``     heading control by a bias on the stroke; the linear sway–yaw model and the gain design
- ``manoeuvre``   turn metrics: time to the commanded heading, peak yaw rates, fitted circle
- ``top_view``    the vehicle's outline in earth axes, for pictures
"""
