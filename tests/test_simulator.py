"""The Python face of the simulator: construction, rollouts, faults, measurements, physics, GIL.

Physics here complements the Rust tests in crates/tumble-core/tests/: it checks that the laws
hold through the binding (numpy in, numpy out), on the arrays users see.
"""

from __future__ import annotations

import doctest
import math
import sys
import threading
import time

import numpy as np
import pytest

import tumble

G = 9.81
UPRIGHT = np.array([0.0, 0.0, math.pi / 2, 0.0])


def swing_targets(steps: int, dt: float = 0.001, period: float = 0.15, amp: float = 2.0) -> np.ndarray:
    """Servo targets that swing the body between +amp and -amp every `period` seconds."""
    k = np.arange(steps)
    return np.where(((k + 0.5) * dt / period).astype(int) % 2 == 0, amp, -amp).reshape(-1, 1)


# --------------------------------------------------------------------------------------------
# Construction
# --------------------------------------------------------------------------------------------


def test_defaults(acrobot):
    sim = tumble.Simulator(acrobot)
    assert sim.dt == 0.001
    assert sim.integrator == "euler"
    assert sim.gains == [(200.0, 20.0)]  # the figure file's gains
    assert sim.coord_names == ["x", "y", "theta", "waist"]
    assert sim.terrain.name == "flat"


def test_figure_by_object_name_or_path(acrobot, write_toml):
    path = write_toml(acrobot.source, "acro.toml")
    for fig in (acrobot, "acrobot", path, str(path)):
        assert tumble.Simulator(fig).figure.coord_names == ["x", "y", "theta", "waist"]


@pytest.mark.parametrize(
    "kp, kd, want",
    [(50.0, 5.0, (50.0, 5.0)), (50.0, None, (50.0, 20.0)), (None, 7.0, (200.0, 7.0)), (0.0, 0.0, (0.0, 0.0))],
)
def test_kp_kd_override_every_servo(kp, kd, want, write_toml):
    assert tumble.Simulator("acrobot", kp=kp, kd=kd).gains == [want]
    # every servo of a figure with several joints, whatever the file says
    three = """
name = "three"
[[link]]
name = "a"
length = 1.0
mass = 1.0
[[link]]
name = "b"
length = 1.0
mass = 1.0
[[link]]
name = "c"
length = 1.0
mass = 1.0
[[joint]]
name = "ab"
parent = "a"
child = "b"
kp = 200.0
kd = 20.0
[[joint]]
name = "bc"
parent = "b"
child = "c"
kp = 200.0
kd = 20.0
"""
    assert tumble.Simulator(write_toml(three), kp=kp, kd=kd).gains == [want, want]


def test_override_changes_the_motion():
    # the gains really reach the servos: a softer servo moves the waist less in 0.1 s
    tg = np.full((100, 1), 1.0)
    stiff = tumble.Simulator("acrobot", kp=200, kd=20).rollout(UPRIGHT, np.zeros(4), tg)
    soft = tumble.Simulator("acrobot", kp=20, kd=2).rollout(UPRIGHT, np.zeros(4), tg)
    assert abs(stiff.q[-1, 3]) > 2 * abs(soft.q[-1, 3]) > 0


def test_bad_integrator_is_an_input_error():
    with pytest.raises(tumble.InputError, match=r'"euler" or "rk4".*"rk2"') as ei:
        tumble.Simulator("acrobot", integrator="rk2")
    assert isinstance(ei.value, tumble.TumbleError) and isinstance(ei.value, ValueError)
    assert tumble.Simulator("acrobot", integrator="rk4").integrator == "rk4"


@pytest.mark.parametrize("dt", [0.0, -0.001, float("nan"), float("inf")])
def test_dt_must_be_positive(dt):
    with pytest.raises(tumble.InputError, match="dt must be a positive"):
        tumble.Simulator("acrobot", dt=dt)


@pytest.mark.parametrize("kp", [-5.0, float("nan"), float("inf")])
def test_bad_gain_override_is_refused(kp):
    with pytest.raises(tumble.InputError, match="kp"):
        tumble.Simulator("acrobot", kp=kp)


# --------------------------------------------------------------------------------------------
# Rollout: shapes, times, contact flags, input checks
# --------------------------------------------------------------------------------------------


def test_rollout_shapes_and_first_row(acrobot):
    sim = tumble.Simulator(acrobot)
    q0 = np.array([0.25, 0.0, math.pi / 2 + 0.1, -0.3])
    qd0 = np.array([0.1, 0.0, 0.2, -0.4])
    steps = 250
    r = sim.rollout(q0, qd0, np.full((steps, 1), 0.5))
    assert r.ok and r.fault is None
    assert r.t.shape == (steps + 1,)
    assert r.q.shape == r.qd.shape == (steps + 1, 4)
    assert r.contact.shape == (steps + 1, 3)
    assert r.contact.dtype == np.bool_
    assert r.q.dtype == r.qd.dtype == np.float64
    assert np.array_equal(r.q[0], q0) and np.array_equal(r.qd[0], qd0)
    np.testing.assert_allclose(r.t, np.arange(steps + 1) * 0.001, rtol=1e-12, atol=1e-15)
    assert r.t[0] == 0.0


def test_rollout_time_follows_dt():
    sim = tumble.Simulator("acrobot", dt=0.004, integrator="rk4")
    r = sim.rollout(UPRIGHT, np.zeros(4), np.zeros((10, 1)))
    np.testing.assert_allclose(r.t, 0.004 * np.arange(11), rtol=1e-12)


def test_zero_steps_gives_the_start_only():
    r = tumble.Simulator("acrobot").rollout(UPRIGHT, np.zeros(4), np.zeros((0, 1)))
    assert r.q.shape == (1, 4) and r.contact.shape == (1, 3) and r.t.tolist() == [0.0]
    assert np.array_equal(r.q[0], UPRIGHT)


def test_rollouts_are_deterministic_and_continue_each_other():
    sim = tumble.Simulator("acrobot", kp=50, kd=5)
    q0 = np.array([0.0, 0.0, math.pi / 2 + 0.2, 0.0])
    tg = swing_targets(600)
    a = sim.rollout(q0, np.zeros(4), tg)
    b = tumble.Simulator("acrobot", kp=50, kd=5).rollout(q0, np.zeros(4), tg)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd) and np.array_equal(a.contact, b.contact)
    # the same simulator again: no hidden state carried between rollouts
    c = sim.rollout(q0, np.zeros(4), tg)
    assert np.array_equal(a.q, c.q)


def test_standing_acrobot_touches_with_its_foot_only():
    # upright, foot exactly at y = 0: "in contact" means penetrating (y < 0), so the first row
    # is not in contact; the foot sinks into the ground at once and stays in; joint and head never
    sim = tumble.Simulator("acrobot", kp=200, kd=20)
    r = sim.rollout(UPRIGHT, np.zeros(4), np.zeros((500, 1)))
    assert r.ok
    assert r.contact[0].tolist() == [False, False, False]
    assert r.contact[1:, 0].all()
    assert not r.contact[:, 1:].any()
    # the contact flags agree with the foot's height in every row
    foot_y = sim.measure(r.q, r.qd).points["foot"][:, 1]
    assert np.array_equal(r.contact[:, 0], foot_y < 0.0)
    # it stands: the foot sinks a little (penalty contact) and the figure stays upright
    assert -2e-3 < foot_y[-1] < 0.0
    assert abs(r.q[-1, 2] - math.pi / 2) < 1e-6


def test_lying_below_the_surface_puts_every_point_in_contact():
    q0 = np.array([0.0, -1e-3, 0.0, 0.0])  # lying along +x, 1 mm into the ground
    r = tumble.Simulator("acrobot").rollout(q0, np.zeros(4), np.zeros((5, 1)))
    assert r.contact[0].tolist() == [True, True, True]


def test_contact_follows_the_terrain():
    # on ground at y = 0.5 the same start is in the air, and the fall reaches the ground
    sim = tumble.Simulator("acrobot", terrain=tumble.Terrain.flat(0.5))
    q0 = np.array([0.0, 0.7, math.pi / 2, 0.0])
    r = sim.rollout(q0, np.zeros(4), np.zeros((400, 1)))
    foot_y = sim.measure(r.q, r.qd).points["foot"][:, 1]
    assert not r.contact[0, 0]
    assert r.contact[:, 0].any()
    assert np.array_equal(r.contact[:, 0], foot_y < 0.5)


def test_wrong_q0_length_names_the_coordinates():
    sim = tumble.Simulator("acrobot")
    for bad in (np.zeros(3), np.zeros(5), np.zeros((2, 4))):
        with pytest.raises(tumble.InputError, match=r"q0 .*\(x, y, theta, waist\)"):
            sim.rollout(bad, np.zeros(4), np.zeros((3, 1)))
    with pytest.raises(tumble.InputError, match=r"qd0 .*\(x, y, theta, waist\)"):
        sim.rollout(UPRIGHT, np.zeros(2), np.zeros((3, 1)))
    with pytest.raises(tumble.InputError, match=r"\(theta, waist\)"):
        tumble.Simulator("acrobot-pinned").rollout(UPRIGHT, np.zeros(4), np.zeros((3, 1)))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_are_refused(bad):
    sim = tumble.Simulator("acrobot")
    tg = np.zeros((10, 1))
    tg[7, 0] = bad
    with pytest.raises(tumble.InputError, match="targets must be finite"):
        sim.rollout(UPRIGHT, np.zeros(4), tg)
    q0 = UPRIGHT.copy()
    q0[2] = bad
    with pytest.raises(tumble.InputError, match="finite"):
        sim.rollout(q0, np.zeros(4), np.zeros((10, 1)))
    qd0 = np.zeros(4)
    qd0[0] = bad
    with pytest.raises(tumble.InputError, match="finite"):
        sim.rollout(UPRIGHT, qd0, np.zeros((10, 1)))


def test_targets_with_the_wrong_columns_are_refused():
    sim = tumble.Simulator("acrobot")
    with pytest.raises(tumble.InputError, match="1 columns"):
        sim.rollout(UPRIGHT, np.zeros(4), np.zeros((10, 2)))
    with pytest.raises(tumble.InputError, match="2-D"):
        sim.rollout(UPRIGHT, np.zeros(4), np.zeros((10, 1, 1)))


def test_one_dimensional_targets_for_a_one_joint_figure():
    sim = tumble.Simulator("acrobot")
    tg = np.linspace(-1.0, 1.0, 300)
    a = sim.rollout(UPRIGHT, np.zeros(4), tg)
    b = sim.rollout(UPRIGHT, np.zeros(4), tg.reshape(-1, 1))
    assert a.q.shape == (301, 4)
    assert np.array_equal(a.q, b.q)
    # lists work too
    c = sim.rollout(UPRIGHT.tolist(), [0.0] * 4, tg.tolist())
    assert np.array_equal(a.q, c.q)


ROD = """
name = "rod"
[root]
kind = "pinned"
[[link]]
name = "rod"
length = 2.0
mass = 3.0
[[point]]
name = "tip"
link = "rod"
at = 2.0
"""


def test_a_figure_without_joints(write_toml):
    sim = tumble.Simulator(write_toml(ROD))
    assert sim.coord_names == ["theta"] and sim.gains == []
    r = sim.rollout([0.0], [0.0], np.zeros((5, 0)))
    assert r.q.shape == (6, 1)
    # a horizontal rod pinned at one end: theta'' = -m g (l/2) / (m l^2 / 3)
    qdd = sim.accelerations([0.0], [0.0], [])
    assert qdd[0] == pytest.approx(-3.0 * G * 1.0 / (3.0 * 4.0 / 3.0), rel=1e-12)


def test_one_dimensional_targets_for_a_figure_without_joints(write_toml):
    r = tumble.Simulator(write_toml(ROD)).rollout([0.0], [0.0], np.zeros(5))
    assert r.q.shape == (6, 1)


# --------------------------------------------------------------------------------------------
# Faults: NaN and runaways never reach the returned rows
# --------------------------------------------------------------------------------------------


def _assert_valid_until_fault(r, max_speed=1e3):
    step, reason = r.fault
    assert not r.ok
    assert isinstance(step, int) and isinstance(reason, str) and reason
    # rows 0..step were recorded: the start and the state before each step up to the bad one
    assert r.t.shape == (step + 1,)
    assert r.q.shape[0] == r.qd.shape[0] == r.contact.shape[0] == step + 1
    assert np.isfinite(r.q).all() and np.isfinite(r.qd).all() and np.isfinite(r.t).all()
    assert (np.abs(r.qd[1:]) <= max_speed).all()
    return step, reason


def test_absurd_gain_runs_away_and_is_caught(sky):
    sim = tumble.Simulator("acrobot", terrain=sky, dt=0.01, kp=1e12)
    q0 = np.array([0.0, 5.0, 1.0, 0.5])
    r = sim.rollout(q0, np.zeros(4), np.full((1000, 1), 2.0))
    step, reason = _assert_valid_until_fault(r)
    assert step == 0 and "speed limit" in reason
    assert np.array_equal(r.q[0], q0)


def test_an_unstable_servo_is_caught_after_some_valid_steps(sky):
    # kp 1e4 with dt 0.01 and no damping: explicit integration is unstable and grows
    sim = tumble.Simulator("acrobot", terrain=sky, dt=0.01, kp=1e4, kd=0)
    q0 = np.array([0.0, 5.0, 1.0, 0.5])
    r = sim.rollout(q0, np.zeros(4), np.full((2000, 1), 2.0))
    step, reason = _assert_valid_until_fault(r)
    assert step >= 2 and "speed limit" in reason
    # the rows before the fault are the same as a clean rollout of just those steps
    clean = sim.rollout(q0, np.zeros(4), np.full((step, 1), 2.0))
    assert clean.ok
    assert np.array_equal(clean.q, r.q) and np.array_equal(clean.qd, r.qd)


def test_a_huge_initial_velocity_is_caught(sky):
    sim = tumble.Simulator("acrobot", terrain=sky)
    r = sim.rollout(np.array([0.0, 5.0, 1.0, 0.5]), np.array([0.0, 0.0, 0.0, 5e3]), np.zeros((100, 1)))
    step, reason = _assert_valid_until_fault(r)
    assert step == 0 and "speed limit" in reason


def test_an_overflowing_torque_is_caught_as_non_finite(sky):
    sim = tumble.Simulator("acrobot", terrain=sky, kp=1e308)
    r = sim.rollout(np.array([0.0, 5.0, 1.0, 0.5]), np.zeros(4), np.full((10, 1), 100.0))
    step, reason = _assert_valid_until_fault(r)
    assert step == 0 and "non-finite" in reason


def test_free_fall_passes_the_speed_limit_at_the_predicted_step(sky):
    # Semi-implicit Euler in free fall: after n steps vy = -g n dt exactly and
    # y = y0 - g dt^2 n (n + 1) / 2. The speed limit is 1000 m/s, so the step that takes |vy|
    # past it is n = ceil(1000 / (g dt)); it is rejected and the rows before it are returned.
    dt = 0.01
    sim = tumble.Simulator("acrobot", terrain=sky, dt=dt, kp=0, kd=0)
    q0 = np.array([0.0, 0.0, 0.0, 0.0])
    r = sim.rollout(q0, np.zeros(4), np.zeros((20000, 1)))
    n_bad = math.ceil(1000.0 / (G * dt))  # the number of steps after which |vy| > 1000
    step, reason = _assert_valid_until_fault(r)
    assert step == n_bad - 1 and "speed limit" in reason
    n = np.arange(step + 1)
    np.testing.assert_allclose(r.qd[:, 1], -G * dt * n, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r.q[:, 1], -G * dt * dt * n * (n + 1) / 2, rtol=1e-9, atol=1e-9)
    # nothing turns or drifts sideways (beyond rounding)
    np.testing.assert_allclose(r.q[:, [0, 2, 3]], 0.0, atol=1e-8)


# --------------------------------------------------------------------------------------------
# Measurements against hand values
# --------------------------------------------------------------------------------------------


def test_measure_upright_acrobot():
    sim = tumble.Simulator("acrobot")
    m = sim.measure([0.7, 0.0, math.pi / 2, 0.0], np.zeros(4))
    assert set(m.points) == {"foot", "joint", "head"}
    np.testing.assert_allclose(m.points["foot"], [[0.7, 0.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(m.points["joint"], [[0.7, 1.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(m.points["head"], [[0.7, 2.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(m.com, [[0.7, 1.0, 0.0, 0.0]], atol=1e-15)
    assert m.potential_energy[0] == pytest.approx(20 * G * 1.0, rel=1e-14)
    assert m.kinetic_energy[0] == 0.0
    assert m.angular_momentum[0] == 0.0


def test_measure_upright_acrobot_rotating_about_its_foot():
    # qd = (0, 0, w, 0): the whole figure turns counter-clockwise about the foot
    w = 2.0
    m = tumble.Simulator("acrobot").measure(UPRIGHT, [0.0, 0.0, w, 0.0])
    np.testing.assert_allclose(m.points["head"][0], [0.0, 2.0, -2.0 * w, 0.0], atol=1e-14)
    np.testing.assert_allclose(m.com[0], [0.0, 1.0, -1.0 * w, 0.0], atol=1e-14)
    i_com = 2 * 10.0 / 12.0 + 2 * 10.0 * 0.5**2  # both links about the figure's centre of mass
    i_foot = 2 * 10.0 / 12.0 + 10.0 * 0.5**2 + 10.0 * 1.5**2
    assert m.angular_momentum[0] == pytest.approx(i_com * w, rel=1e-13)  # counter-clockwise > 0
    assert m.kinetic_energy[0] == pytest.approx(0.5 * i_foot * w * w, rel=1e-13)


def test_measure_translating_acrobot():
    m = tumble.Simulator("acrobot").measure([1.0, 2.0, 0.3, -0.4], [3.0, -4.0, 0.0, 0.0])
    np.testing.assert_allclose(m.com[0, 2:], [3.0, -4.0], atol=1e-14)
    for p in m.points.values():
        np.testing.assert_allclose(p[0, 2:], [3.0, -4.0], atol=1e-14)
    assert m.kinetic_energy[0] == pytest.approx(0.5 * 20 * 25, rel=1e-14)
    assert abs(m.angular_momentum[0]) < 1e-12


def test_measure_pinned_acrobot_horizontal_and_bent():
    sim = tumble.Simulator("acrobot-pinned")
    # horizontal, straight, turning counter-clockwise at w about the pin
    w = 1.5
    m = sim.measure([0.0, 0.0], [w, 0.0])
    np.testing.assert_allclose(m.points["foot"][0], [0.0, 0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(m.points["joint"][0], [1.0, 0.0, 0.0, w], atol=1e-15)
    np.testing.assert_allclose(m.points["head"][0], [2.0, 0.0, 0.0, 2 * w], atol=1e-15)
    np.testing.assert_allclose(m.com[0], [1.0, 0.0, 0.0, w], atol=1e-15)
    assert m.potential_energy[0] == 0.0
    i_pin = 2 * 10.0 / 12.0 + 10.0 * 0.25 + 10.0 * 2.25
    assert m.kinetic_energy[0] == pytest.approx(0.5 * i_pin * w * w, rel=1e-14)
    assert m.angular_momentum[0] == pytest.approx((2 * 10.0 / 12.0 + 2 * 10.0 * 0.25) * w, rel=1e-14)
    # leg along +x, body bent up by 90 degrees: head at (1, 1), com at (0.75, 0.25)
    m = sim.measure([0.0, math.pi / 2], [0.0, 0.0])
    np.testing.assert_allclose(m.points["head"][0, :2], [1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(m.com[0, :2], [0.75, 0.25], atol=1e-15)
    assert m.potential_energy[0] == pytest.approx(10 * G * 0.5, rel=1e-14)
    # hanging straight down: the lowest energy
    m = sim.measure([-math.pi / 2, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(m.points["head"][0, :2], [0.0, -2.0], atol=1e-15)
    assert m.potential_energy[0] == pytest.approx(-20 * G * 1.0, rel=1e-14)


def test_measure_a_batch_equals_one_at_a_time():
    sim = tumble.Simulator("acrobot")
    r = sim.rollout([0.0, 0.3, 1.3, 0.4], [0.5, 1.0, 2.0, -1.0], swing_targets(300))
    batch = sim.measure(r.q, r.qd)
    assert batch.com.shape == (301, 4)
    assert batch.points["head"].shape == (301, 4)
    assert batch.angular_momentum.shape == batch.kinetic_energy.shape == batch.potential_energy.shape == (301,)
    for k in (0, 1, 150, 300):
        one = sim.measure(r.q[k], r.qd[k])
        assert np.array_equal(one.com[0], batch.com[k])
        for name in ("foot", "joint", "head"):
            assert np.array_equal(one.points[name][0], batch.points[name][k])
        assert one.angular_momentum[0] == batch.angular_momentum[k]
        assert one.kinetic_energy[0] == batch.kinetic_energy[k]
        assert one.potential_energy[0] == batch.potential_energy[k]


def test_measure_refuses_the_wrong_width():
    with pytest.raises(tumble.InputError, match=r"\(rows, 4\)"):
        tumble.Simulator("acrobot").measure(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(tumble.InputError):
        tumble.Simulator("acrobot").measure(np.zeros((3, 4)), np.zeros((2, 4)))


# --------------------------------------------------------------------------------------------
# Physics through Python
# --------------------------------------------------------------------------------------------


def test_flight_conserves_angular_momentum_with_the_servo_working(sky, flight_start):
    q0, qd0 = flight_start
    sim = tumble.Simulator("acrobot", terrain=sky, integrator="rk4", kp=200, kd=20)
    r = sim.rollout(q0, qd0, swing_targets(500))
    assert r.ok
    assert np.ptp(r.q[:, 3]) > 1.0, "the servo must swing the body"
    L = sim.measure(r.q, r.qd).angular_momentum
    assert abs(L[0]) > 1.0
    assert np.abs(L - L[0]).max() < 1e-5


def test_flight_conserves_energy_with_the_servo_off(sky, flight_start):
    q0, qd0 = flight_start
    sim = tumble.Simulator("acrobot", terrain=sky, integrator="rk4", kp=0, kd=0)
    r = sim.rollout(q0, qd0, np.zeros((1000, 1)))
    assert r.ok and np.ptp(r.q[:, 3]) > 0.5, "the body must move relative to the leg"
    m = sim.measure(r.q, r.qd)
    e = m.kinetic_energy + m.potential_energy
    assert np.abs(e - e[0]).max() < 1e-6
    # and energy is really exchanged between kinetic and potential
    assert np.ptp(m.kinetic_energy) > 10.0


def test_the_servo_does_work_in_flight(sky, flight_start):
    # the negative control of the energy test: with the servo on, energy is not conserved
    q0, qd0 = flight_start
    sim = tumble.Simulator("acrobot", terrain=sky, integrator="rk4", kp=200, kd=20)
    r = sim.rollout(q0, qd0, swing_targets(500))
    m = sim.measure(r.q, r.qd)
    e = m.kinetic_energy + m.potential_energy
    assert np.abs(e - e[0]).max() > 1.0


@pytest.mark.parametrize("integrator, tol", [("rk4", 1e-6), ("euler", 5e-2)])
def test_flight_centre_of_mass_follows_the_parabola(sky, flight_start, integrator, tol):
    q0, qd0 = flight_start
    sim = tumble.Simulator("acrobot", terrain=sky, integrator=integrator, kp=200, kd=20)
    r = sim.rollout(q0, qd0, swing_targets(500))
    c = sim.measure(r.q, r.qd).com
    c0, t = c[0], r.t
    want = np.stack([c0[0] + c0[2] * t, c0[1] + c0[3] * t - 0.5 * G * t * t], axis=1)
    assert np.abs(c[:, :2] - want).max() < tol
    np.testing.assert_allclose(c[:, 2], c0[2], atol=tol * 10)


def test_euler_step_is_semi_implicit(sky, flight_start):
    # one explicit step: qd1 = qd0 + dt qdd(q0, qd0), then q1 = q0 + dt qd1 (the new velocity)
    q0, qd0 = flight_start
    dt = 0.001
    sim = tumble.Simulator("acrobot", terrain=sky, dt=dt, implicit=False)
    qdd = sim.accelerations(q0, qd0, [0.8])
    r = sim.rollout(q0, qd0, [[0.8]])
    qd1 = qd0 + dt * qdd
    np.testing.assert_allclose(r.qd[1], qd1, rtol=0, atol=1e-14)
    np.testing.assert_allclose(r.q[1], q0 + dt * qd1, rtol=0, atol=1e-14)


def test_implicit_damping_is_the_servo_damping_at_the_end_of_the_step(sky, flight_start):
    """(M + dt kd) qdd = Q - h: the Euler step's acceleration is the one whose servo damping is
    taken at the velocity the step ends with. Rebuilt from accelerations() with the change of
    the damping torque as an extra joint torque."""
    q0, qd0 = flight_start
    dt, kd = 0.001, 20.0
    sim = tumble.Simulator("acrobot", terrain=sky, dt=dt, kp=200, kd=kd)
    assert sim.implicit
    r = tumble.Simulator("acrobot", terrain=sky, dt=dt, kp=200, kd=kd).rollout(q0, qd0, [[0.8]])
    qdd = (r.qd[1] - qd0) / dt
    # the same acceleration, with the servo's damping at qd1 instead of qd0
    extra = np.array([-kd * (r.qd[1][3] - qd0[3])])
    want = sim.accelerations(q0, qd0, [0.8], torque=extra)
    np.testing.assert_allclose(qdd, want, rtol=0, atol=1e-9)
    explicit = tumble.Simulator("acrobot", terrain=sky, dt=dt, kp=200, kd=kd, implicit=False).rollout(q0, qd0, [[0.8]])
    assert not np.array_equal(explicit.qd[1], r.qd[1])


def test_rk4_step_is_the_classic_scheme(sky, flight_start):
    # in flight no anchors matter, so one explicit RK4 step can be rebuilt from accelerations()
    q0, qd0 = flight_start
    dt = 0.01
    sim = tumble.Simulator("acrobot", terrain=sky, dt=dt, integrator="rk4", implicit=False)

    def f(q, qd):
        return qd, sim.accelerations(q, qd, [0.8])

    k1 = f(q0, qd0)
    k2 = f(q0 + dt / 2 * k1[0], qd0 + dt / 2 * k1[1])
    k3 = f(q0 + dt / 2 * k2[0], qd0 + dt / 2 * k2[1])
    k4 = f(q0 + dt * k3[0], qd0 + dt * k3[1])
    q1 = q0 + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    qd1 = qd0 + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    r = sim.rollout(q0, qd0, [[0.8]])
    np.testing.assert_allclose(r.q[1], q1, rtol=0, atol=1e-13)
    np.testing.assert_allclose(r.qd[1], qd1, rtol=0, atol=1e-12)


def test_pinned_acrobot_conserves_energy(pinned):
    sim = tumble.Simulator(pinned, integrator="rk4", kp=0, kd=0)
    r = sim.rollout([0.3, 0.5], [0.0, 0.0], np.zeros((1000, 1)))
    m = sim.measure(r.q, r.qd)
    e = m.kinetic_energy + m.potential_energy
    assert np.abs(e - e[0]).max() < 1e-5
    # the foot never leaves the pin
    np.testing.assert_allclose(m.points["foot"][:, :2], 0.0, atol=1e-15)


# --------------------------------------------------------------------------------------------
# Penalty contact through Python: a point mass (a link whose centre of mass is its contact point)
# --------------------------------------------------------------------------------------------

BALL = """
name = "ball"
[[link]]
name = "ball"
length = 0.2
mass = 2.0
com = 0.0
[[point]]
name = "p"
link = "ball"
at = 0.0
contact = true
"""
STEP = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.5), (3.0, 0.5)]


def _ball(write_toml, terrain=None, friction=None):
    t = tumble.Terrain.from_points("step", STEP, friction=friction) if terrain is None else terrain
    return tumble.Simulator(write_toml(BALL, "ball.toml"), terrain=t)


def test_contact_normal_spring(write_toml):
    sim = _ball(write_toml)
    # on top of the step, 1 cm deep: k d = 1e5 * 0.01 = 1000 N straight up on 2 kg
    qdd = sim.accelerations([2.0, 0.49, 0.0], [0.0, 0.0, 0.0], [])
    np.testing.assert_allclose(qdd, [0.0, 1000.0 / 2.0 - G, 0.0], atol=1e-9)
    # on or above the surface: no force
    for y in (0.5, 0.6):
        np.testing.assert_allclose(sim.accelerations([2.0, y, 0.0], [0.0] * 3, []), [0.0, -G, 0.0], atol=1e-12)


def test_contact_pushes_out_of_a_step_face_not_up_through_the_step(write_toml):
    # 1 cm inside the face x = 1 and 30 cm below the top: the closest surface point is on the
    # face, so the push is 1000 N along -x and nothing vertical
    sim = _ball(write_toml)
    qdd = sim.accelerations([1.01, 0.2, 0.0], [0.0, 0.0, 0.0], [])
    np.testing.assert_allclose(qdd, [-1000.0 / 2.0, -G, 0.0], atol=1e-9)


def test_contact_damping_is_one_sided(write_toml):
    sim = _ball(write_toml)
    # moving down at 0.1 m/s, 1 cm deep: 1000 + 1000 * 0.1 N
    qdd = sim.accelerations([2.0, 0.49, 0.0], [0.0, -0.1, 0.0], [])
    assert qdd[1] == pytest.approx(1100.0 / 2.0 - G, rel=1e-12)
    # leaving fast, 1 mm deep: 100 - 1000 * 5 < 0, so no force at all (never a pull)
    qdd = sim.accelerations([2.0, 0.499, 0.0], [0.0, 5.0, 0.0], [])
    assert qdd[1] == pytest.approx(-G, rel=1e-12)


def test_contact_tangential_damping_and_friction_cap(write_toml):
    # a fresh touch anchors where the point is, so only tangential damping acts: -700 v_t
    sim = _ball(write_toml)
    qdd = sim.accelerations([2.0, 0.49, 0.0], [0.1, 0.0, 0.0], [])
    assert qdd[0] == pytest.approx(-70.0 / 2.0, rel=1e-12)
    # capped by mu f_n: with mu = 0.05 the cap is 50 N
    sim = _ball(write_toml, friction=0.05)
    qdd = sim.accelerations([2.0, 0.49, 0.0], [0.1, 0.0, 0.0], [])
    assert qdd[0] == pytest.approx(-50.0 / 2.0, rel=1e-12)


def test_a_resting_ball_sticks_on_a_shallow_slope_and_slides_on_a_steep_one(write_toml):
    def slid(deg):
        a = math.radians(deg)
        slope = tumble.Terrain.from_points("slope", [(-50.0, -50.0 * math.tan(a)), (50.0, 50.0 * math.tan(a))], friction=0.5)
        sim = tumble.Simulator(write_toml(BALL, "ball.toml"), terrain=slope, integrator="euler")
        r = sim.rollout([0.0, 0.0, 0.0], [0.0] * 3, np.zeros((1500, 0)))
        assert r.ok
        return r.q[300, 0] - r.q[-1, 0]  # distance slid down-slope after settling

    critical = math.degrees(math.atan(0.5))  # 26.6 degrees
    assert abs(slid(critical - 5)) < 1e-6
    assert slid(critical + 5) > 0.1


# --------------------------------------------------------------------------------------------
# Reference accelerations (DESIGN.md section 2)
# --------------------------------------------------------------------------------------------

REF_Q = np.array([0.0, 1.0, math.pi / 2 + 0.3, 0.7])
REF_QD = np.array([0.5, -1.0, 2.0, -3.0])
REF_QDD = np.array([-8.1336800418, -7.1104664970, -11.9179039085, 23.0409708750])


def test_reference_accelerations():
    sim = tumble.Simulator("acrobot", kp=0, kd=0)
    qdd = sim.accelerations(REF_Q, REF_QD, [0.0], [15.0])
    assert qdd.shape == (4,)
    np.testing.assert_allclose(qdd, REF_QDD, rtol=0, atol=1e-9)


def test_reference_accelerations_through_the_servo():
    # kp (target - phi) - kd phid = 15 N m when target = phi + (15 + kd phid) / kp
    kp, kd = 200.0, 20.0
    target = REF_Q[3] + (15.0 + kd * REF_QD[3]) / kp
    sim = tumble.Simulator("acrobot", kp=kp, kd=kd)
    np.testing.assert_allclose(sim.accelerations(REF_Q, REF_QD, target), REF_QDD, rtol=0, atol=1e-9)
    # servo torque and extra torque add
    np.testing.assert_allclose(sim.accelerations(REF_Q, REF_QD, target - 5.0 / kp, 5.0), REF_QDD, atol=1e-9)


def test_accelerations_refuse_wrong_lengths():
    sim = tumble.Simulator("acrobot")
    with pytest.raises(tumble.InputError, match="one per joint"):
        sim.accelerations(REF_Q, REF_QD, [0.0, 0.0])
    with pytest.raises(tumble.InputError, match="one per joint"):
        sim.accelerations(REF_Q, REF_QD, [0.0], [1.0, 2.0])
    with pytest.raises(tumble.InputError, match=r"\(x, y, theta, waist\)"):
        sim.accelerations(REF_Q[:3], REF_QD, [0.0])


def test_accelerations_leave_the_state_alone():
    # a pure function: calling it twice gives the same answer, and it does not disturb rollouts
    sim = tumble.Simulator("acrobot")
    q = np.array([0.0, -0.01, math.pi / 2, 0.0])  # in the ground: contact force included
    a1 = sim.accelerations(q, np.zeros(4), [0.0])
    a2 = sim.accelerations(q, np.zeros(4), [0.0])
    assert np.array_equal(a1, a2)
    # 1 cm deep: the ground pushes up with k d = 1000 N on 20 kg, against gravity
    assert a1[1] == pytest.approx(1000.0 / 20.0 - G, rel=1e-9)


# --------------------------------------------------------------------------------------------
# The GIL is released while a rollout runs
# --------------------------------------------------------------------------------------------


def test_rollout_releases_the_gil():
    """While one thread runs a long rollout, another Python thread keeps counting.

    The switch interval is raised for the test so the interpreter never preempts the rollout
    thread on its own: the counter can only advance between the rollout thread's two reads if
    the rollout gave the GIL up. The counting thread yields with sleep(0) so the rollout thread
    gets the GIL back at once when it finishes. Nothing here depends on how fast anything is.
    """
    sim = tumble.Simulator("acrobot-pinned", kp=0, kd=0)
    targets = np.zeros((2_000_000, 1))
    counter = [0]
    seen: dict[str, int] = {}
    stop = threading.Event()
    counting = threading.Event()

    def count():
        counting.set()
        while not stop.is_set():
            counter[0] += 1
            time.sleep(0)

    def run():
        seen["before"] = counter[0]
        r = sim.rollout([0.3, 0.2], [0.0, 0.0], targets)
        seen["after"] = counter[0]
        seen["rows"] = r.q.shape[0]

    old = sys.getswitchinterval()
    sys.setswitchinterval(60.0)
    counter_thread = threading.Thread(target=count, daemon=True)
    try:
        counter_thread.start()
        assert counting.wait(30.0)
        runner = threading.Thread(target=run)
        runner.start()
        runner.join()
    finally:
        stop.set()
        counter_thread.join()
        sys.setswitchinterval(old)
    assert seen["rows"] == 2_000_001
    assert seen["after"] > seen["before"], "no other thread ran during the rollout: the GIL was held"


# --------------------------------------------------------------------------------------------
# The docstrings' examples
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("module", ["tumble", "tumble.simulator", "tumble.resources", "tumble.errors"])
def test_docstring_examples(module):
    mod = __import__(module, fromlist=["_"])
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
