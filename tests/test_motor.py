import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tractive.physics import motor
from tractive.vehicle.params import Motor
from tractive.errors import InvalidInputError


def test_torque_and_current_are_proportional():
    # eq. 9: T = Km I
    assert motor.armature_current_a(550.0, 3.0) == pytest.approx(550.0 / 3.0)
    assert motor.developed_torque_n_m(100.0, 2.5) == pytest.approx(250.0)


def test_back_emf():
    # eq. 10: 3000 rpm = 314.159 rad/s, Km 0.5 V s/rad -> 157.08 V
    assert motor.back_emf_v(3000 * 2 * np.pi / 60, 0.5) == pytest.approx(157.0796, rel=1e-6)


def test_dc_motor_steady_state():
    # A 48 V motor, Km 0.2, Ra 0.05 Ohm, carrying 10 N m at steady state: I = 50 A,
    # omega = (48 - 50 * 0.05) / 0.2 = 227.5 rad/s, and eq. 11 with dI/dt = 0 gives back 48 V.
    w = motor.steady_state_speed_rad_per_s(48.0, 10.0, 0.2, 0.05)
    assert w == pytest.approx(227.5)
    assert motor.terminal_voltage_v(50.0, 0.0, w, 0.2, 0.05, 1e-3) == pytest.approx(48.0)
    # no-load speed V/Km, stall torque Km V / Ra
    assert motor.steady_state_speed_rad_per_s(48.0, 0.0, 0.2, 0.05) == pytest.approx(240.0)
    assert motor.steady_state_speed_rad_per_s(48.0, 0.2 * 48.0 / 0.05, 0.2, 0.05) == pytest.approx(0.0, abs=1e-12)


def test_inductance_term():
    # eq. 11: L dI/dt adds 5 mH * 200 A/s = 1 V
    v0 = motor.terminal_voltage_v(10.0, 0.0, 100.0, 1.0, 0.1, 5e-3)
    v1 = motor.terminal_voltage_v(10.0, 200.0, 100.0, 1.0, 0.1, 5e-3)
    assert v1 - v0 == pytest.approx(1.0)


@given(
    current=st.floats(-500, 500),
    rate=st.floats(-1e4, 1e4),
    speed=st.floats(-1000, 1000),
    km=st.floats(0.01, 10),
    ra=st.floats(0, 1),
    la=st.floats(0, 0.1),
)
def test_terminal_power_splits_into_shaft_copper_and_inductor(current, rate, speed, km, ra, la):
    v = motor.terminal_voltage_v(current, rate, speed, km, ra, la)
    torque = motor.developed_torque_n_m(current, km)
    parts = motor.shaft_power_w(torque, speed) + motor.copper_loss_w(current, ra) + motor.inductor_power_w(current, rate, la)
    assert v * current == pytest.approx(parts, rel=1e-9, abs=1e-6)
    assert motor.copper_loss_w(current, ra) >= 0.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(motor_constant_v_s_per_rad=0.0, armature_resistance_ohm=0.1, armature_inductance_h=0.0), "motor_constant"),
        (dict(motor_constant_v_s_per_rad=1.0, armature_resistance_ohm=-0.1, armature_inductance_h=0.0), "armature_resistance_ohm = -0.1 ohm"),
        (dict(motor_constant_v_s_per_rad=1.0, armature_resistance_ohm=0.1, armature_inductance_h=float("nan")), "not finite"),
        (dict(motor_constant_v_s_per_rad="3", armature_resistance_ohm=0.1, armature_inductance_h=0.0), "must be a number"),
    ],
)
def test_bad_motor_parameters(kwargs, message):
    with pytest.raises(InvalidInputError, match=message):
        Motor(type="pmdc", max_power_w=1e5, max_torque_n_m=500.0, max_speed_rad_per_s=600.0, **kwargs)


def test_loss_model_efficiency_at_a_point():
    """k_c T^2 + k_i w + k_w w^3 + C by hand at 100 N m and 500 rad/s (50 kW shaft)."""
    from tractive.vehicle.params import Motor as MotorSpec

    spec = MotorSpec(type="loss_model", max_power_w=150e3, max_torque_n_m=300.0, max_speed_rad_per_s=1400.0,
                 copper_loss_w_per_n2_m2=0.1, iron_loss_w_per_rad_per_s=1.0, windage_loss_w_per_rad3_per_s3=1e-6,
                 constant_loss_w=200.0)
    loss = 0.1 * 100.0**2 + 1.0 * 500.0 + 1e-6 * 500.0**3 + 200.0  # 1000 + 500 + 125 + 200 W
    assert float(motor.electrical_power_w(spec, 500.0, 100.0)) == pytest.approx(50e3 + loss, rel=1e-14)
    # the same loss in regeneration: 50 kW braking returns 50 kW minus the loss
    assert float(motor.electrical_power_w(spec, 500.0, -100.0)) == pytest.approx(-50e3 + loss, rel=1e-14)
    # standing still with no torque: no constant loss either
    assert float(motor.electrical_power_w(spec, 0.0, 0.0)) == 0.0
    # efficiency rises with load at a fixed speed up to where copper loss equals the fixed losses
    tq = np.linspace(5.0, 300.0, 400)
    eta = 500.0 * tq / motor.electrical_power_w(spec, 500.0, tq)
    best = tq[np.argmax(eta)]
    assert best == pytest.approx(np.sqrt((500.0 + 125.0 + 200.0) / 0.1), rel=0.01)


def test_loss_model_needs_its_copper_coefficient():
    from tractive.vehicle.params import Motor as MotorSpec

    with pytest.raises(InvalidInputError, match="copper_loss_w_per_n2_m2 is required for motor.type = 'loss_model'"):
        MotorSpec(type="loss_model", max_power_w=1e5, max_torque_n_m=300.0, max_speed_rad_per_s=1400.0)
    with pytest.raises(InvalidInputError, match="iron_loss_w_per_rad_per_s"):
        MotorSpec(type="loss_model", max_power_w=1e5, max_torque_n_m=300.0, max_speed_rad_per_s=1400.0,
              copper_loss_w_per_n2_m2=0.1, iron_loss_w_per_rad_per_s=-1.0)


def test_constant_efficiency_is_bounded_as_a_drive_over_a_cycle():
    spec = dict(type="constant_efficiency", max_power_w=1e5, max_torque_n_m=300.0, max_speed_rad_per_s=1400.0)
    assert Motor(**spec, efficiency=0.9).efficiency == 0.9
    assert Motor(**spec, efficiency=1.0).efficiency == 1.0
    # 0.3 (or 0.009, 90 % read as a percentage of a percent) is no car's drive over a cycle: refused, saying why
    for bad in (0.5, 0.3, 0.009):
        with pytest.raises(InvalidInputError, match=r"motor\.efficiency = .* out of range; allowed: > 0\.5 and <= 1 "
                                                    r"\(a constant efficiency stands for the motor over a whole"):
            Motor(**spec, efficiency=bad)
