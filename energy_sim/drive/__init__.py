"""Electrical drive chain of a robot, Meike et al. 2014 (12)-(35).

Motor torque and speed per axis → PMSM losses → inverters → shared DC bus
(capacitor, brake chopper) → diode rectifier, plus brakes and cabinet → grid
power P_ac, as a whole-trace call (:func:`simulate_drive`) or a streaming
``step()`` (:class:`DriveChain`, :class:`DriveBank` for several robots, the
forward simulation's step hook; :class:`RecordingBank` keeps every step).
"""

from energy_sim.drive.brakes import (
    T_MIN_S,
    BrakeSchedule,
    brake_schedule,
    effective_brake_delay,
    moving_from_speed,
)
from energy_sim.drive.chain import (
    AverageCurrents,
    BankSample,
    DriveBank,
    DriveChain,
    DriveSample,
    PowerTrace,
    simulate_drive,
)
from energy_sim.drive.converters import InverterParams, RectifierParams, load_losses
from energy_sim.drive.dc_bus import (
    DcBus,
    DcBusParams,
    DcBusSample,
    DcBusState,
    DcBusTrace,
    simulate_dc_bus,
    voltage_bounds,
)
from energy_sim.drive.kr210 import KR210_INVERTERS, KR210_MOTORS
from energy_sim.drive.ledger import EnergyLedger, energy_ledger
from energy_sim.drive.motor import (
    MotorConstants,
    MotorParams,
    MotorPower,
    motor_constants,
    motor_power,
)
from energy_sim.drive.params import DriveParams
from energy_sim.drive.recorder import RecordingBank

__all__ = (
    "KR210_INVERTERS",
    "KR210_MOTORS",
    "T_MIN_S",
    "AverageCurrents",
    "BankSample",
    "BrakeSchedule",
    "DcBus",
    "DcBusParams",
    "DcBusSample",
    "DcBusState",
    "DcBusTrace",
    "DriveBank",
    "DriveChain",
    "DriveParams",
    "DriveSample",
    "EnergyLedger",
    "InverterParams",
    "MotorConstants",
    "MotorParams",
    "MotorPower",
    "PowerTrace",
    "RecordingBank",
    "RectifierParams",
    "brake_schedule",
    "effective_brake_delay",
    "energy_ledger",
    "load_losses",
    "motor_constants",
    "motor_power",
    "moving_from_speed",
    "simulate_dc_bus",
    "simulate_drive",
    "voltage_bounds",
)
