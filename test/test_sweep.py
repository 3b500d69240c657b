"""Sweeps: cases and keys, per-case statistics, and the Dask run equal to the cases one by one."""
import math

import numpy as np
import pytest

from vload_ros.core.sweep import (case_key, cases, OCTAVE_CENTRES, octave_psd, parse_sweep,
                                  psd_column, run_case)

SMALL = {'mode': 'grid', 'duration': 2.0,
         'axes': {'road_class': ['B', 'E'], 'vehicle': ['paper_hcm4', 'paper_qcm'],
                  'speed': [12.0, 25.0], 'scatter': [0.0, 0.1]}}


def test_grid_and_random_cases_with_stable_keys():
    grid = cases(parse_sweep(SMALL))
    assert len(grid) == 16 and len({c['key'] for c in grid}) == 16
    assert [c['key'] for c in grid] == [c['key'] for c in cases(parse_sweep(SMALL))]
    changed = dict(SMALL, duration=3.0)
    assert not {c['key'] for c in grid} & {c['key'] for c in cases(parse_sweep(changed))}
    rnd = {'mode': 'random', 'samples': 20, 'seed': 4,
           'axes': {'speed': {'min': 5.0, 'max': 30.0}, 'road_seed': {'min': 0, 'max': 9},
                    'vehicle': ['paper_hcm4', 'truck_2axle']}}
    a, b = cases(parse_sweep(rnd)), cases(parse_sweep(rnd))
    assert a == b and len(a) == 20
    assert all(5.0 <= c['speed'] <= 30.0 and 0 <= c['road_seed'] <= 9 for c in a)
    assert all(isinstance(c['road_seed'], int) for c in a)
    assert case_key(a[0]) == a[0]['key']


def test_case_statistics_are_the_runs_own():
    from vload_ros.core.batch import simulate

    from vload_ros.core.sweep import case_model, case_road
    case = cases(parse_sweep(SMALL))[-1]          # E road, qcm, 25 m/s, scatter 0.1
    result = run_case(case, history=True)
    model, road = case_model(case), case_road(case)
    ref = simulate(model, road, case['speed'], case['duration'], case['dt'],
                   initial_state='quasi_static')
    for row in result['rows']:
        f = ref[f'F_{row["wheel"]}']
        assert row['samples'] == f.size
        assert row['mean'] == pytest.approx(f.mean(), rel=1e-12)
        assert row['std'] == pytest.approx(f.std(), rel=1e-9)
        assert row['max'] == f.max() and row['min'] == f.min()
        assert np.array_equal(result['history'][f'F_{row["wheel"]}'], f)
    assert result['rows'][0]['lift_offs'] > 0


def test_octave_psd_puts_a_sine_in_its_band():
    dt = 1e-3
    t = np.arange(40000) * dt
    amplitude = 100.0
    psd = octave_psd(1000.0 + amplitude * np.sin(2 * math.pi * 16.0 * t), dt)
    band = psd_column(16.0)
    width = 16.0 * (math.sqrt(2.0) - 1.0 / math.sqrt(2.0))
    # The band's power (mean PSD x width) is the sine's variance A^2 / 2.
    assert psd[band] * width == pytest.approx(amplitude ** 2 / 2, rel=0.02)
    others = [psd[psd_column(fc)] for fc in OCTAVE_CENTRES if fc not in (16.0,)]
    assert max(v for v in others if not math.isnan(v)) < 1e-3 * psd[band]


@pytest.mark.parametrize('data, message', [
    ({'axes': {'colour': ['red']}}, 'axes.colour is not an axis'),
    ({'axes': {'speed': []}}, 'axes.speed must be a non-empty list'),
    ({'mode': 'random', 'axes': {'speed': [1.0]}}, 'samples must be >= 1'),
    ({'duration': -1}, 'duration must be a number > 0 (s)'),
    ({'mode': 'lattice'}, 'mode must be one of grid, random'),
])
def test_sweep_validation_errors(data, message):
    with pytest.raises(ValueError) as exc:
        parse_sweep(data)
    assert message in str(exc.value) and '\n' not in str(exc.value)


def test_dask_sweep_equals_cases_run_one_by_one_and_resumes(tmp_path):
    pytest.importorskip('distributed')
    pq = pytest.importorskip('pyarrow.parquet')
    from vload_ros.cli.sweep import close_local, local_client, run_sweep

    todo = cases(parse_sweep(SMALL))[:6]
    out = tmp_path / 'sweep.parquet'
    client = local_client(2)
    try:
        assert len(client.scheduler_info()['workers']) == 2
        addresses = list(client.scheduler_info()['workers'])
        assert all(a.startswith('tcp://127.0.0.1:') for a in addresses)
        assert run_sweep(todo[:4], out, client) == 4
        assert run_sweep(todo, out, client) == 2          # resumed: the first four are kept
    finally:
        close_local(client)
    table = pq.read_table(out).to_pylist()
    expected = [row for case in todo for row in run_case(case)['rows']]
    key = lambda r: (r['key'], r['wheel'])              # noqa: E731
    assert sorted(map(key, table)) == sorted(map(key, expected))
    by_key = {key(r): r for r in table}
    for row in expected:
        got = by_key[key(row)]
        for name, value in row.items():
            if isinstance(value, float) and math.isnan(value):
                assert math.isnan(got[name]), name
            elif isinstance(value, float):
                # A worker runs one BLAS thread, this process several: sums in another order
                # differ in the last bits, and a PSD band sums thousands of them (seen: 1.1e-12).
                assert got[name] == pytest.approx(value, rel=1e-10, abs=1e-300), name
            else:
                assert got[name] == value, name


def test_a_closing_worker_drops_only_its_heartbeat_failure():
    pytest.importorskip('distributed')
    import logging
    import types
    from distributed.core import Status
    from vload_ros.cli.dask_quiet import _WhileClosing, HEARTBEAT_FAILED

    worker = types.SimpleNamespace(status=Status.running)
    quiet = _WhileClosing(worker)

    def record(msg):
        return logging.LogRecord('distributed.worker', logging.ERROR, __file__, 1, msg, (), None)

    heartbeat = record(HEARTBEAT_FAILED + '.')
    assert quiet.filter(heartbeat)                       # a running worker: still logged
    worker.status = Status.closing
    assert not quiet.filter(heartbeat)                   # closing: dropped
    assert quiet.filter(record('Unexpected exception during heartbeat. Closing worker.'))
