"""Energy ledger of one robot's run: where the grid energy E_ac went.

All energies are the rectangle-rule integrals Σ P·Δt that the DC-bus recursion
(29) itself uses, so the ledger closes to rounding:

    E_ac = E_mech_net + E_Cu + E_Fe + E_add + E_inv_loss + E_rec_loss
           + E_D + E_br + E_cab + ΔW_C

ΔW_C = W_C(end) − W_C(before the first sample): energy left stored in the bus
capacitor (negative when the run drained it, e.g. from U_dc,0 down to U_dc,d).
E_mech_net is the net shaft energy Σ τ_m·ω_m (motoring minus braking, with the
brakes closed nothing); the motor losses are split as Meike (18)-(20), the
inverter losses (22) and rectifier losses (33) are load-dependent only (their
constant parts are inside P_cab).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from energy_sim.drive.chain import PowerTrace


@dataclasses.dataclass(frozen=True)
class EnergyLedger:
    """Energies of one run [J]; see the module docstring for the identity."""

    E_ac_J: float  #: drawn from the grid, ∫P_ac
    E_mech_net_J: float  #: net shaft energy, ∫Σ P_m
    E_Cu_J: float  #: motor copper losses, ∫Σ P_Cu
    E_Fe_J: float  #: motor iron losses, ∫Σ P_Fe
    E_add_J: float  #: motor additional losses, ∫Σ P_add
    E_inv_loss_J: float  #: inverter load-dependent losses, ∫Σ P_inv_loss
    E_rec_loss_J: float  #: rectifier load-dependent losses, ∫P_rec_loss
    E_D_J: float  #: dissipated in the brake chopper, ∫P_D
    E_br_J: float  #: brake coils, ∫P_br
    E_cab_J: float  #: cabinet, ∫P_cab
    dW_C_J: float  #: capacitor energy end − start

    @property
    def E_losses_J(self) -> float:
        """Motor + inverter + rectifier losses [J]."""
        return self.E_Cu_J + self.E_Fe_J + self.E_add_J + self.E_inv_loss_J + self.E_rec_loss_J

    @property
    def residual_J(self) -> float:
        """E_ac minus the sum of all destinations [J]; 0 up to rounding."""
        parts = self.E_mech_net_J + self.E_losses_J + self.E_D_J + self.E_br_J + self.E_cab_J
        return self.E_ac_J - (parts + self.dW_C_J)

    @property
    def relative_residual(self) -> float:
        """|residual| / E_ac (or |residual| if E_ac is 0)."""
        return abs(self.residual_J) / (abs(self.E_ac_J) or 1.0)


def energy_ledger(trace: PowerTrace) -> EnergyLedger:
    """The :class:`EnergyLedger` of ``trace``."""
    dt = trace.dt

    def E(P: np.ndarray) -> float:
        if np.ndim(dt) == 0:
            return float(np.sum(P)) * dt
        P = np.asarray(P)
        return float(np.sum(P * (dt if P.ndim == 1 else dt[:, None])))

    return EnergyLedger(
        E_ac_J=E(trace.P_ac),
        E_mech_net_J=E(trace.P_m),
        E_Cu_J=E(trace.P_Cu),
        E_Fe_J=E(trace.P_Fe),
        E_add_J=E(trace.P_add),
        E_inv_loss_J=E(trace.P_inv_loss),
        E_rec_loss_J=E(trace.P_rec_loss),
        E_D_J=E(trace.P_D),
        E_br_J=E(trace.P_br),
        E_cab_J=E(trace.P_cab),
        dW_C_J=float(trace.W_C[-1]) - trace.W_C0,
    )
