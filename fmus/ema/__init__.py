"""flapcosim.ema: the electromechanical actuator of [A24] §3.2 (PMSM, cascade control, SVPWM
inverter, direct-drive roller screw, anchorage), pure Python/numba, FMI-free.

Shipped inside EMA.fmu as the package `flap_ema`: modules import each other relatively only.
"""
