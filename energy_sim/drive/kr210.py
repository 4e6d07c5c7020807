"""KR210-class default drive parameters, from ``docs/kr210_parameters.md``.

KUKA publishes no motor or DC-link data for the KR 210 (§4b, §5: "not found"),
so the per-axis motor rows are the GUESS values of §8; what is computed from
them is marked DER with the method. Replace any row when better data turn up.

Rated efficiency η_N is not in §8. Estimate: at the rated point, iron losses
equal copper losses (a common balance of servo-motor designs), which with (13)-
(15) gives η_N = (1 − k_η,add)/(1 + 2·P_Rs,N/P_m,N); the values below are that
rule rounded to 0.01 (0.9565, 0.9508, 0.9543, 0.8902, 0.8373, 0.8176), which
keeps every P_Fe,N > 0 (66-114 W).
"""

from __future__ import annotations

from energy_sim.drive.converters import InverterParams
from energy_sim.drive.motor import MotorParams

TAU_N_NM = (13.0, 15.0, 11.0, 4.5, 3.0, 2.0)  # §8 "stall/rated torque", rated part (GUESS)
N_N_RPM = (3000.0,) * 6  # §8 rated speed (GUESS)
K_T_NM_A = (1.8, 1.8, 1.8, 1.2, 1.0, 0.9)  # §8 kT (GUESS); I_N = τ_N/k_T (DER, (17))
R_S0_OHM = (0.4, 0.4, 0.5, 1.5, 2.5, 3.5)  # §8 R_phase line-neutral (GUESS), taken at 20 °C
POLE_PAIRS = (4,) * 6  # §8 (GUESS, typical 8-pole servo)
P_BRAKE_W = (35.0, 35.0, 35.0, 20.0, 20.0, 20.0)  # §8 brake release power (DER, Siemens tables)
ETA_N = (0.96, 0.95, 0.95, 0.89, 0.84, 0.82)  # estimate, rule in the module docstring
ETA_INV = 0.95  # §8 drive (inverter) efficiency (GUESS)

KR210_MOTORS: tuple[MotorParams, ...] = tuple(
    MotorParams(
        tau_N_Nm=tau,
        n_N_rpm=n,
        I_N_A=tau / kt,
        eta_N=eta,
        R_s0_ohm=r,
        pole_pairs=p,
        P_brake_W=pb,
    )
    for tau, n, kt, eta, r, p, pb in zip(
        TAU_N_NM, N_N_RPM, K_T_NM_A, ETA_N, R_S0_OHM, POLE_PAIRS, P_BRAKE_W, strict=True
    )
)

# Inverters: "motor-size-matched" servo modules (§4b, SEC): I_inv,N = I_ph,N of the
# motor; load-dependent losses at rated load from η_inv = 0.95 (§8, GUESS):
# P_inv,loss,N = (1/η_inv − 1)·P_mel,N (DER, 40-261 W); k_igbt = 0.8 (GUESS).
KR210_INVERTERS: tuple[InverterParams, ...] = tuple(
    InverterParams(P_loss_N_W=(1.0 / ETA_INV - 1.0) * m.P_mel_N_W, I_N_A=m.I_N_A, k_igbt=0.8)
    for m in KR210_MOTORS
)

# Cabinet standby with drives ready and brakes closed, median of six KUKA robots of
# the Škoda cell (§5a / §8 "P_brakes-closed/drives-ready ≈ 254 W", MEAS). It holds
# P_rec,const and P_inv,const as Meike's P_cab does.
P_CAB_W = 254.0
