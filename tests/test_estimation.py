import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import chi2

from quadtrack.components.unicycle import unicycle_step
from quadtrack.estimation.estimator import EstimatorConfig, QuadtrackEstimator
from quadtrack.estimation.motion_models import extrapolate
from quadtrack.estimation.predictor import (
    PolynomialPredictor,
    PredictorConfig,
    fit_regularized_polynomial,
    regularization_gram,
)
from tests import synthetic as syn

PAPER_KNOWN = EstimatorConfig(kind="paper", inputs="known")


def test_fit_without_regularization_equals_polyfit() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(-1.0, 0.0, 40)
    p = 0.3 + 2.0 * t - 0.7 * t**2 + 0.2 * t**3 + rng.normal(0, 0.01, t.size)
    for order in (1, 2, 3):
        ours = fit_regularized_polynomial(t, p, order, lam=0.0)
        np.testing.assert_allclose(ours, np.polyfit(t, p, order)[::-1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("order", "r"), [(3, 2), (4, 2), (4, 1), (5, 3)])
def test_regularization_term_equals_quadrature(order: int, r: int) -> None:
    rng = np.random.default_rng(order)
    c = rng.normal(size=order + 1)
    t0, t1 = -0.8, 0.3
    deriv = np.polynomial.polynomial.polyder(c, r)
    numeric, _ = quad(lambda t: np.polynomial.polynomial.polyval(t, deriv) ** 2, t0, t1)
    assert c @ regularization_gram(order, r, t0, t1) @ c == pytest.approx(numeric, rel=1e-10)


def test_regularization_is_the_papers_objective() -> None:
    """The closed form minimizes sum |P(t_i)-p_i|^2 + L lam integral |P''|^2: any perturbation costs more."""
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 1.0, 25)
    p = np.sin(3 * t) + rng.normal(0, 0.05, t.size)
    lam, order = 0.01, 4

    def cost(c: np.ndarray) -> float:
        fit = np.polynomial.polynomial.polyval(t, c)
        penalty, _ = quad(
            lambda s: np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c, 2)) ** 2, 0, 1
        )
        return float(np.sum((fit - p) ** 2) + len(t) * lam * penalty)

    best = fit_regularized_polynomial(t, p, order, lam)
    for _ in range(20):
        assert cost(best) < cost(best + rng.normal(0, 1e-3, order + 1))


def _fed_polynomial(x0: float, t0: float, lam: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities the polynomial predictor makes 0 and 0.6 s ahead after 2 s of a car at
    1.25 m/s along x from ``x0``, the clock starting at ``t0``."""
    est = QuadtrackEstimator(EstimatorConfig(kind="paper"), 0.02)
    pred = PolynomialPredictor(PredictorConfig(kind="polynomial", order=2, window_s=1.0, lam=lam), 0.02)
    rng = np.random.default_rng(7)
    for k in range(100):
        z = np.array([x0 + 1.25 * k * 0.02, 5.0, 0.0, 0.0]) + rng.normal(0, 0.01, 4) if k % 5 == 0 else None
        e = est.step(t0 + k * 0.02, z).estimate
        assert e is not None
        pred.observe(e)
    out = pred.predict(np.array([0.0, 0.6]))
    assert out.source == "polynomial"
    return out.positions, out.velocities


def test_polynomial_predictor_is_invariant_to_where_and_when() -> None:
    """The same drive 1000 m away and an hour later predicts the same path, shifted by 1000 m: time is shifted
    to now and positions keep their precision (no ill-conditioned normal equations)."""
    pos0, vel0 = _fed_polynomial(0.0, 0.0)
    pos1, vel1 = _fed_polynomial(1000.0, 3600.0)
    np.testing.assert_allclose(pos1 - [1000.0, 0.0, 0.0], pos0, atol=1e-6)
    np.testing.assert_allclose(vel1, vel0, atol=1e-6)
    # and it extrapolates the line: 0.75 m in 0.6 s at 1.25 m/s
    assert pos0[1, 0] - pos0[0, 0] == pytest.approx(0.75, abs=0.03)
    assert vel0[1, 0] == pytest.approx(1.25, abs=0.05)


def test_polynomial_regularization_bends_less() -> None:
    """A larger lambda penalizes acceleration: on a straight drive the heavily regularized fit's velocity at
    the horizon differs from its velocity now by less than the lightly regularized one's."""
    _, light = _fed_polynomial(0.0, 0.0, lam=1e-6)
    _, heavy = _fed_polynomial(0.0, 0.0, lam=10.0)
    assert np.linalg.norm(heavy[1] - heavy[0]) < np.linalg.norm(light[1] - light[0])


def test_polynomial_predictor_falls_back_with_too_few_points() -> None:
    est = QuadtrackEstimator(EstimatorConfig(kind="paper"), 0.02)
    pred = PolynomialPredictor(PredictorConfig(kind="polynomial", order=2), 0.02)
    e = est.step(0.0, np.array([1.0, 2.0, 0.0, 0.5])).estimate
    assert e is not None
    pred.observe(e)
    out = pred.predict(np.array([0.2, 0.4]))
    assert out.source == "model"
    np.testing.assert_allclose(out.positions[:, :2], [[1.0, 2.0], [1.0, 2.0]], atol=1e-9)


def test_extrapolation_matches_the_unicycle() -> None:
    x = np.array([1.0, 2.0, 0.0, 0.5, 2.0, 0.4, 0.3])
    times = np.arange(1, 31) * 0.02
    pos, vel, yaw = extrapolate(x, times)
    state = x[:5].copy()
    for k in range(300):
        state = unicycle_step(state, 0.4, 0.3, 0.002)
        if (k + 1) % 10 == 0:
            i = (k + 1) // 10 - 1
            np.testing.assert_allclose(pos[i], state[:3], atol=1e-5)
            assert yaw[i] == pytest.approx(state[3])
            np.testing.assert_allclose(vel[i, :2], state[4] * np.array([math.cos(state[3]), math.sin(state[3])]))


def test_straight_run_position_rmse_below_measurement_sigma() -> None:
    start, program = syn.straight(1.25)
    run = syn.run(start, program, PAPER_KNOWN, seconds=20.0, seed=3)
    sigma = math.sqrt(3 * 1e-4)  # the camera's 3-D position error, r = 1e-4 per axis
    assert syn.position_rmse(run) < sigma


@pytest.mark.slow
def test_paper_filter_is_consistent_nees() -> None:
    """Averaged NEES over trials stays inside its two-sided 99 % chi-square bounds at almost every step."""
    trials, seconds = 24, 10.0
    start, program = syn.straight(1.25)
    nees = []
    for seed in range(trials):
        run = syn.run(start, program, PAPER_KNOWN, seconds=seconds, seed=100 + seed)
        row = []
        for k, e in enumerate(run.estimates):
            err = e.x - run.truth[k]
            err[3] = math.remainder(err[3], 2 * math.pi)
            row.append(float(err @ np.linalg.solve(e.P, err)))
        nees.append(row)
    mean = np.mean(nees, axis=0)[50:]  # after the initial transient (speed starts unknown)
    lo, hi = chi2.ppf([0.005, 0.995], trials * 5) / trials
    inside = np.mean((mean > lo) & (mean < hi))
    assert inside > 0.9, f"only {inside:.0%} of steps inside [{lo:.2f}, {hi:.2f}], mean NEES {mean.mean():.2f}"
    assert 4.0 < mean.mean() < 6.0


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["paper", "ctra", "imm"])
def test_circle_across_pi_has_no_yaw_jump(kind: str) -> None:
    start, program = syn.circle(speed=2.0, radius=4.0, yaw0=3.0)
    run = syn.run(start, program, EstimatorConfig(kind=kind), seconds=15.0)
    yaw_err = [math.remainder(e.yaw - run.truth[k, 3], 2 * math.pi) for k, e in enumerate(run.estimates)]
    assert max(abs(v) for v in yaw_err[25:]) < 0.1  # never a 2 pi jump, anywhere on the three laps
    steps = np.abs([math.remainder(b.yaw - a.yaw, 2 * math.pi) for a, b in itertools.pairwise(run.estimates)])
    assert steps.max() < 0.2  # corrections of a few noise sigmas at updates; a wrap error would be ~2 pi
    assert min(e.yaw for e in run.estimates) < -3.0 and max(e.yaw for e in run.estimates) > 3.0


@pytest.mark.slow
def test_turn_model_beats_paper_model_on_a_circle() -> None:
    start, program = syn.circle(speed=2.0, radius=4.0)
    paper = syn.prediction_rmse(syn.run(start, program, EstimatorConfig(kind="paper"), seconds=15.0))
    ctra = syn.prediction_rmse(syn.run(start, program, EstimatorConfig(kind="ctra"), seconds=15.0))
    imm = syn.prediction_rmse(syn.run(start, program, EstimatorConfig(kind="imm"), seconds=15.0))
    assert ctra < 0.5 * paper and imm < 0.5 * paper, (paper, ctra, imm)


@pytest.mark.slow
def test_outlier_is_rejected_and_counted() -> None:
    start, program = syn.straight(1.25)

    def inject(k: int, t: float, z: np.ndarray) -> np.ndarray:
        return z + np.array([1.0, 0.0, 0.0, 0.0]) if k == 500 else z

    def drop(k: int, t: float, z: np.ndarray) -> np.ndarray | None:
        return None if k == 500 else z

    dropped = syn.run(start, program, EstimatorConfig(), seconds=12.0, seed=5, measurement_filter=drop)
    dirty = syn.run(start, program, EstimatorConfig(), seconds=12.0, seed=5, measurement_filter=inject)
    assert dirty.estimator.stats.rejected == 1 and dropped.estimator.stats.rejected == 0
    # the outlier left no trace: the run is the one in which that frame never arrived
    for a, b in zip(dirty.estimates, dropped.estimates, strict=True):
        np.testing.assert_array_equal(a.x, b.x)


def test_dropouts_coast_grow_covariance_and_recover() -> None:
    start, program = syn.straight(1.25)

    def drop(k: int, t: float, z: np.ndarray) -> np.ndarray | None:
        return None if 5.0 <= t < 7.0 else z

    run = syn.run(start, program, EstimatorConfig(), seconds=12.0, seed=2, measurement_filter=drop)
    trace = [np.trace(e.position_cov) for e in run.estimates]
    k_start, k_end = 250, 349
    assert trace[k_end] > 20 * trace[k_start]
    assert all(b >= a for a, b in itertools.pairwise(trace[k_start : k_end + 1]))
    coast_err = np.linalg.norm(run.estimates[k_end].position - run.truth[k_end, :3])
    assert coast_err < 3 * math.sqrt(trace[k_end])  # the grown covariance covers the coasting error
    late = [np.linalg.norm(run.estimates[k].position - run.truth[k, :3]) for k in range(450, 600)]
    assert max(late) < 0.04
    assert run.estimator.stats.resets == 0


def test_a_car_that_jumps_is_followed_after_two_frames() -> None:
    """A car that jumps 5 m (e.g. a mis-association): the first frame there is held back, the second agrees with
    it, so the pair is a new motion, not two outliers: the track follows without a restart."""
    start, program = syn.straight(1.0)

    def jump(k: int, t: float, z: np.ndarray) -> np.ndarray:
        return z + np.array([0.0, 5.0, 0.0, 0.0]) if t >= 5.0 else z

    run = syn.run(start, program, EstimatorConfig(), seconds=10.0, seed=1, measurement_filter=jump)
    stats = run.estimator.stats
    assert stats.reaccepted == 1 and stats.rejected == 0 and stats.resets == 0
    after = round(5.2 / syn.CONTROL_DT)  # the second frame after the jump
    assert abs(run.estimates[after].position[1] - run.truth[after, 1] - 5.0) < 0.3
    final = run.estimates[-1].position - run.truth[-1, :3]
    assert abs(final[1] - 5.0) < 0.05


def test_a_track_that_keeps_disagreeing_restarts() -> None:
    """Frames that neither the track nor a maneuver through the previous frame explain (here: each 1 m off in a
    new direction, then the car 5 m away) mean the track is lost: it restarts from the next frame."""
    start, program = syn.straight(1.0)
    rng = np.random.default_rng(3)

    def scatter(k: int, t: float, z: np.ndarray) -> np.ndarray:
        if 5.0 <= t < 5.0 + 5 * 0.1:
            angle = rng.uniform(-math.pi, math.pi)
            return z + np.array([math.cos(angle), math.sin(angle), 0.0, 0.0])
        return z + np.array([0.0, 5.0, 0.0, 0.0]) if t >= 5.5 else z

    run = syn.run(start, program, EstimatorConfig(), seconds=10.0, seed=1, measurement_filter=scatter)
    stats = run.estimator.stats
    assert stats.resets == 1 and stats.rejected == EstimatorConfig().reset_after_rejections
    final = run.estimates[-1].position - run.truth[-1, :3]
    assert abs(final[1] - 5.0) < 0.05


def test_late_frames_are_applied_at_their_capture_time() -> None:
    """Frames delivered 0.1 s late and replayed from their capture time give exactly the estimate of the
    same frames delivered on time, once both have received them all."""
    config = EstimatorConfig()
    rng = np.random.default_rng(4)
    frames = {k: np.array([1.5 * k * 0.02, 0.0, 0.0, 0.0]) + rng.normal(0, 0.01, 4) for k in range(0, 300, 5)}
    on_time = QuadtrackEstimator(config, 0.02)
    late = QuadtrackEstimator(config, 0.02)
    delay = 5
    for k in range(300 + delay):
        t = k * 0.02
        on = on_time.step(t, frames.get(k)).estimate
        zl = frames.get(k - delay)
        lt = late.step(t, zl, t_capture=(k - delay) * 0.02 if zl is not None else None).estimate
    assert late.stats.late == len(frames)
    assert late.stats.too_late == 0 and late.stats.updates == on_time.stats.updates
    assert on is not None and lt is not None
    np.testing.assert_allclose(lt.x, on.x, atol=1e-9)
    np.testing.assert_allclose(lt.P, on.P, atol=1e-12)


def test_frames_out_of_order_are_applied_at_their_capture_time() -> None:
    """A frame captured between two applied ones but delivered after both is applied in its place: the result is
    the estimate of the three frames in order."""
    config = EstimatorConfig()
    frames = {0: np.array([0.0, 0.0, 0.0, 0.0]), 5: np.array([0.1, 0.0, 0.0, 0.0]), 10: np.array([0.2, 0.0, 0.0, 0.0])}
    ordered, shuffled = QuadtrackEstimator(config, 0.02), QuadtrackEstimator(config, 0.02)
    for k in range(11):
        ordered.step(k * 0.02, frames.get(k))
        if k in (0, 10):
            shuffled.step(k * 0.02, frames[k])
        else:
            shuffled.step(k * 0.02)
    late = shuffled.step(11 * 0.02, frames[5], t_capture=5 * 0.02)
    on = ordered.step(11 * 0.02).estimate
    assert late.frame == "accepted" and late.estimate is not None and on is not None
    np.testing.assert_allclose(late.estimate.x, on.x, atol=1e-12)
    np.testing.assert_allclose(late.estimate.P, on.P, atol=1e-12)


def test_frames_older_than_the_history_are_dropped_and_counted() -> None:
    est = QuadtrackEstimator(EstimatorConfig(history_s=0.2), 0.02)
    for k in range(51):
        est.step(k * 0.02, np.array([0.02 * k, 0.0, 0.0, 0.0]) if k % 5 == 0 else None)
    before = est.estimate_at(51 * 0.02)
    step = est.step(51 * 0.02, np.array([0.5, 0.0, 0.0, 0.0]), t_capture=10 * 0.02)
    assert est.stats.too_late == 1 and step.frame == "too_late"
    after = step.estimate
    assert before is not None and after is not None
    np.testing.assert_array_equal(after.x, before.x)


def test_an_outlier_as_the_first_frame_is_forgotten_at_once() -> None:
    """The track starts from a 1 m outlier. Its speed is still unknown (5 m/s std), so the next frame, a true
    one, passes the gate and pulls the estimate back: within 5 cm a frame later, and it stays there."""
    start, program = syn.straight(1.25)

    def first_is_outlier(k: int, t: float, z: np.ndarray) -> np.ndarray:
        return z + np.array([1.0, 0.0, 0.0, 0.0]) if k == 0 else z

    run = syn.run(start, program, EstimatorConfig(), seconds=4.0, seed=3, measurement_filter=first_is_outlier)
    err = [np.linalg.norm(e.position - run.truth[k, :3]) for k, e in enumerate(run.estimates)]
    assert err[0] > 0.9 and err[5] < 0.05 and max(err[25:]) < 0.05
    assert run.estimator.stats.resets == 0
