"""pontryagin.sweep on threads and on a Dask LocalCluster: 20 one-link problems over the
speed limit 0.3 .. 0.6 give monotone costs equal to single solves."""

import numpy as np
import pytest

import pontryagin
from conftest import EXAMPLES, one_link_with_speed_limit

LIMITS = np.linspace(0.3, 0.6, 20)


@pytest.fixture(scope="module")
def problem():
    return one_link_with_speed_limit()


@pytest.fixture(scope="module")
def threads(problem):
    return pontryagin.sweep(problem, {"x2max": LIMITS}, workers=2)


def test_twenty_speed_limits_give_monotone_costs(threads):
    assert threads.converged == 20 and threads.workers == 2
    assert np.all(np.diff(threads.cost) < 0), threads.cost
    np.testing.assert_array_equal(threads.values[:, 0], LIMITS)
    assert all(s is not None and s.success for s in threads.solutions)
    assert threads.solves_per_second > 0
    # every point but each worker's first started from its neighbour
    warm = [r["warm_from"] for r in threads.rows]
    assert sum(w is not None for w in warm) == 18


def test_the_sweep_equals_single_solves(problem, threads):
    for k in [0, 6, 13, 19]:
        p = dict(problem, constants=dict(problem["constants"], x2max=float(LIMITS[k])))
        single = pontryagin.solve(p)
        assert single.cost == pytest.approx(threads.cost[k], rel=1e-7), k


def test_one_thread_gives_the_same_costs(problem, threads):
    one = pontryagin.sweep(problem, {"x2max": LIMITS}, workers=1)
    assert one.workers == 1
    np.testing.assert_allclose(one.cost, threads.cost, rtol=1e-7)


def test_a_dask_local_cluster_gives_the_same_costs(problem, threads):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_dask = pontryagin.sweep(problem, {"x2max": LIMITS}, client=client)
            # refused here, before any task: the worker would refuse it too
            with pytest.raises(pontryagin.ProblemError, match="did you mean `x2max`"):
                pontryagin.sweep(problem, {"x2mx": LIMITS}, client=client)
    assert on_dask.workers == 2 and on_dask.converged == 20
    np.testing.assert_allclose(on_dask.cost, threads.cost, rtol=1e-7)
    assert {r["worker"] for r in on_dask.rows} == {0, 1}


def test_a_failing_point_does_not_stop_the_others():
    # tf = 0 is not after t0: that point is an error; the others solve.
    r = pontryagin.sweep(EXAMPLES / "one_link.toml", {"tf": [2.0, 0.0, 2.2]}, workers=1)
    assert r.status[0] == "converged" and r.status[2] == "converged"
    assert r.status[1] == "error" and "tf" in r.rows[1]["message"]
    assert r.solutions[1] is None and np.isnan(r.cost[1])
    assert r.rows[2]["warm_from"] == 0


def test_two_axes_make_a_grid_and_bad_names_raise():
    r = pontryagin.sweep(EXAMPLES / "one_link.toml", {"v": [5.0, 6.0], "x1_f": [0.35, 0.4]}, workers=2)
    assert len(r) == 4 and r.converged == 4
    assert r.cost[3] == pytest.approx(2.1212368823308, abs=5e-8)  # v = 6, x1_f = 0.4: the file's problem
    with pytest.raises(pontryagin.ProblemError, match="did you mean `v`"):
        pontryagin.sweep(EXAMPLES / "one_link.toml", {"vv": [1.0]})
    with pytest.raises(ValueError):
        pontryagin.sweep(EXAMPLES / "one_link.toml", {})
    with pytest.raises(pontryagin.ProblemError, match='method = "scop"'):
        pontryagin.sweep(EXAMPLES / "one_link_scop.toml", {"v": [5.0, 6.0]})


def test_bad_values_are_refused_before_solving():
    f = EXAMPLES / "one_link.toml"
    with pytest.raises(ValueError, match="None at position 1"):
        pontryagin.sweep(f, {"v": [5.0, None]})
    with pytest.raises(ValueError, match="no values"):
        pontryagin.sweep(f, {"v": []})
    with pytest.raises(ValueError, match="1-D"):
        pontryagin.sweep(f, {"v": np.ones((2, 2))})
    with pytest.raises(ValueError, match="workers must be a whole number"):
        pontryagin.sweep(f, {"v": [5.0]}, workers=-1)


def test_a_stopped_point_has_no_cost_but_its_row_keeps_the_step_it_reached():
    r = pontryagin.sweep(EXAMPLES / "one_link.toml", {"x1_f": [0.2, 0.4]}, workers=1, warm_start=False, max_steps=2)
    assert r.status == ["max_steps", "max_steps"]
    assert np.all(np.isnan(r.cost)) and np.all(np.isnan(r.final_time))
    assert all(row["c"] < 1 and row["cost"] is not None for row in r.rows)


def test_ctrl_c_stops_a_sweep_after_the_points_under_way(problem):
    import _thread
    import threading
    import time

    threading.Timer(0.5, _thread.interrupt_main).start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        pontryagin.sweep(problem, {"x2max": np.linspace(0.3, 0.6, 40)}, workers=1, warm_start=False)  # about 2 s whole
    assert time.perf_counter() - start < 3
