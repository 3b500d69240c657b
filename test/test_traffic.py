"""
Traffic core: every vehicle of a traffic run equals its own single-vehicle run.

The group stepper (the node's path, ``TrafficSim``) is compared with one Stepper per vehicle,
the batch's fast engine with one ``simulate`` per vehicle, both to 1e-12 relative, on a smooth
road (no lift-off) and a rough one (lift-offs, checked to occur), in both directions, with
parameter scatter. Also: determinism, arrivals, bookkeeping of entries and exits, validation.
"""
import numpy as np
import pytest

from vload_ros.core.batch import simulate
from vload_ros.core.road import iso8608
from vload_ros.core.stepper import Stepper
from vload_ros.core.traffic import (lane_tracks, parse_traffic, TrafficBatch, TrafficSim,
                                    VehicleFactory)

DT = 1e-3


def _desc(rate=0.8, seed=3, scatter=True, extra_classes=()):
    car = {'name': 'car', 'preset': 'paper_hcm4',
           'speed': {'distribution': 'normal', 'mean': 20.0, 'sd': 3.0}}
    if scatter:
        car['scatter'] = {'m_s': 0.1, 'k_1': 0.1, 'l1': 0.05}
    classes = [car, {'name': 'truck', 'preset': 'truck_2axle', 'speed': 15.0},
               {'name': 'quarter', 'preset': 'paper_qcm', 'speed': 25.0}] + list(extra_classes)
    streams = [{'lane': 'east', 'class': 'car', 'rate': rate},
               {'lane': 'west', 'class': 'truck', 'rate': rate / 3},
               {'lane': 'west', 'class': 'quarter', 'rate': rate / 3}]
    return parse_traffic({
        'seed': seed,
        'lanes': [{'name': 'east', 'y': -1.75, 'direction': 1},
                  {'name': 'west', 'y': 1.75, 'direction': -1}],
        'classes': classes, 'arrivals': {'poisson': streams}})


def _stepper_run(v, samples):
    """
    Run vehicle ``v`` alone on its Stepper for ``samples`` steps (the reference of the group).

    Returns a dict of arrays per step and tyre: ``force``, ``contact``, ``state`` (per step),
    ``x`` (road chainage), and the Stepper's ``lift_offs`` and ``landings`` per tyre.
    """
    st = Stepper(v.model, v.road, v.speed, DT, start_x=v.start, initial_state='quasi_static')
    rows = {'force': [], 'contact': [], 'state': [], 'x': []}
    for j in range(samples):
        if j:
            st.step()
        out = st.output_values()
        for key, value in (('force', out.force), ('contact', out.contact),
                           ('state', st.state.copy()), ('x', out.wheel_x)):
            rows[key].append(value)
    run = {key: np.array(value) for key, value in rows.items()}
    run['x'] = v.direction * run['x']
    run.update(lift_offs=st.lift_offs, landings=st.landings)
    return run


def _drive(sim, steps):
    """Record force, state and x per vehicle id from a TrafficSim, step by step."""
    rec = {}
    g = sim.group
    for k in range(steps):
        for i, v in enumerate(g.vehicles):
            rec.setdefault(v.vid, (v, [], [], []))
            _, f, s, x = rec[v.vid]
            w, n2 = v.model.n_wheels, 2 * v.model.n_dof
            f.append(g.force[i, :w].copy())
            s.append(g.state[i, :n2].copy())
            x.append(g.x[i, :w].copy())
        if k + 1 < steps:
            sim.step()
    return rec


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


@pytest.mark.parametrize('road_class, lift', [('A', False), ('E', True)])
def test_group_stepper_equals_each_vehicles_stepper(road_class, lift):
    road = iso8608(road_class, length=60.0, dx=0.05, seed=2)
    sim = TrafficSim(_desc(), road, DT)
    rec = _drive(sim, 5000)
    assert len(rec) >= 6 and {v.direction for v, *_ in rec.values()} == {1, -1}
    lifted = 0
    for v, force, state, x in rec.values():
        ref = _stepper_run(v, len(force))
        lifted += ref['lift_offs'].sum()
        assert _rel(np.array(force), ref['force']) <= 1e-12, v
        assert _rel(np.array(state), ref['state']) <= 1e-12, v
        assert np.array_equal(np.array(x), ref['x'])
    assert (lifted > 0) == lift
    assert (sim.group.n_dof, sim.group.n_wheels) == (4, 2)


@pytest.mark.parametrize('road_class', ['A', 'E'])
def test_fast_engine_equals_each_vehicles_simulate(road_class):
    road = iso8608(road_class, length=60.0, dx=0.05, seed=2)
    run = TrafficBatch(_desc(), road, 9.0, DT, window=1500)
    rows = list(run.chunks())
    table = {k: np.concatenate([c[k] for c in rows]) for k in rows[0]}
    assert len(run.vehicles) >= 6
    for v in run.vehicles:
        n = min(v.exit_step, run.last_step) - v.entry_step + 1
        ref = simulate(v.model, v.road, v.speed, (n - 1) * DT, DT, start_x=v.start,
                       initial_state='quasi_static')
        sel = table['vehicle'] == v.vid
        w = v.model.n_wheels
        f_ref = np.column_stack([ref[f'F_{name}'] for name in v.model.wheel_names])
        x_ref = np.column_stack([ref[f'x_{name}'] for name in v.model.wheel_names])
        assert _rel(table['force'][sel].reshape(n, w), f_ref) <= 1e-12
        assert np.array_equal(table['x'][sel].reshape(n, w), v.direction * x_ref)
        t = table['t'][sel].reshape(n, w)[:, 0]
        assert np.array_equal(t, (v.entry_step + np.arange(n)) * DT)


def test_engines_agree_and_table_is_time_major():
    road = iso8608('D', length=60.0, dx=0.05, seed=4)
    tables = {}
    for engine in ('fast', 'group'):
        run = TrafficBatch(_desc(seed=5), road, 6.0, DT, engine=engine, window=700)
        rows = list(run.chunks())
        tables[engine] = {k: np.concatenate([c[k] for c in rows]) for k in rows[0]}
    fast, group = tables['fast'], tables['group']
    for key in ('t', 'vehicle', 'wheel', 'x', 'y'):
        assert np.array_equal(fast[key], group[key]), key
    # The two engines are the batch engine and the Stepper: equal to their own agreement.
    assert _rel(fast['force'], group['force']) <= 1e-10
    order = np.lexsort((fast['wheel'], fast['vehicle'], fast['t']))
    assert np.array_equal(order, np.arange(order.size))


def test_vehicles_are_deterministic_and_streams_independent():
    road = iso8608('C', length=100.0, dx=0.05, seed=1)

    def vehicles(desc, n=12):
        fac = VehicleFactory(desc, lane_tracks(desc, road), DT)
        return [(v.vclass, v.lane, v.speed, v.entry_step, v.params) for v in
                (next(fac) for _ in range(n))]

    assert vehicles(_desc()) == vehicles(_desc())
    assert vehicles(_desc()) != vehicles(_desc(seed=4))
    more = _desc(extra_classes=[{'name': 'bus', 'preset': 'paper_hcm2', 'speed': 12.0}])
    cars = [v for v in vehicles(_desc(), 40) if v[0] == 'car']
    assert cars[:8] == [v for v in vehicles(more, 40) if v[0] == 'car'][:8]


def test_poisson_counts_and_speed_law():
    road = iso8608('C', length=100.0, dx=0.05, seed=1)
    desc = _desc(rate=0.5)
    fac = VehicleFactory(desc, lane_tracks(desc, road), DT)
    horizon = 4000.0
    cars = []
    for v in fac:
        if v.entry_time > horizon:
            break
        if v.vclass == 'car':
            cars.append(v)
    expected = 0.5 * horizon
    assert abs(len(cars) - expected) < 5 * np.sqrt(expected)
    speeds = np.array([v.speed for v in cars])
    assert abs(speeds.mean() - 20.0) < 0.5 and abs(speeds.std() - 3.0) < 0.4
    masses = np.array([v.params.m_s for v in cars])
    assert abs(masses.std() / 1200.0 - 0.1) < 0.02
    assert masses.min() >= 1200.0 * 0.7 and masses.max() <= 1200.0 * 1.3


def test_sim_bookkeeping_every_step_of_every_vehicle():
    road = iso8608('B', length=40.0, dx=0.05, seed=1)
    sim = TrafficSim(_desc(rate=1.5), road, DT)
    seen = {}
    for _ in range(6000):
        loads = sim.loads()
        assert np.all(np.diff(loads.vehicle) >= 0)
        for vid in np.unique(loads.vehicle):
            seen.setdefault(int(vid), []).append(sim.step_count)
        sim.step()
        for v in sim.left:
            steps = seen[v.vid]
            assert steps == list(range(v.entry_step, v.exit_step + 1))
            rear = v.start + v.speed * (v.last_step * DT) + min(v.model.wheel_offsets)
            assert rear <= v.track.exit_x < rear + v.speed * DT
    assert len(seen) > 10


def test_static_class_carries_its_static_loads():
    desc = parse_traffic({
        'lanes': [{'name': 'a', 'y': 0.0, 'direction': 1}],
        'classes': [{'name': 's', 'preset': 'truck_2axle', 'model': 'static', 'speed': 20.0}],
        'arrivals': {'schedule': [{'t': 0.0, 'lane': 'a', 'class': 's'},
                                  {'t': 0.25, 'lane': 'a', 'class': 's', 'speed': 10.0}]}})
    run = TrafficBatch(desc, iso8608('E', length=30.0, seed=1), 2.0, DT, engine='group')
    rows = list(run.chunks())
    force = np.concatenate([c['force'] for c in rows])
    wheel = np.concatenate([c['wheel'] for c in rows])
    static = run.vehicles[0].model.static_loads
    assert np.array_equal(force, static[wheel])
    assert run.vehicles[1].speed == 10.0 and run.vehicles[1].entry_step == 250


@pytest.mark.parametrize('patch, message', [
    ({'lanes': [{'name': 'a', 'y': 'left', 'direction': 1}]}, 'lanes[a].y must be a number (m)'),
    ({'lanes': [{'name': 'a', 'y': 0.0, 'direction': 2}]}, 'lanes[a].direction must be 1'),
    ({'classes': [{'name': 'c', 'preset': 'paper_hcm4', 'speed': -3}]},
     'classes[c].speed must be in [0.1, 200] m/s'),
    ({'classes': [{'name': 'c', 'preset': 'paper_hcm4', 'speed': 20, 'scatter': {'k': 0.1}}]},
     'classes[c].scatter.k is not a parameter of paper_hcm4'),
    ({'classes': [{'name': 'c', 'preset': 'paper_hcm4', 'speed': 20,
                   'scatter': {'m_s': 0.5}}]}, 'classes[c].scatter.m_s must be in [0, 0.3]'),
    ({'classes': [{'name': 'c', 'preset': 'paper_hcm4', 'speed': 20, 'set': {'m_s': -1}}]},
     'classes[c]: m_s (sprung (body) mass) must be >= 0.001 kg'),
    ({'classes': [{'name': 'c', 'preset': 'paper_hcm4',
                   'speed': {'distribution': 'normal', 'mean': 20}}]},
     'classes[c].speed.sd is missing'),
    ({'arrivals': {'poisson': [{'lane': 'a', 'class': 'c', 'rate': 0}]}},
     'arrivals.poisson[0].rate must be in (0, 100] 1/s'),
    ({'arrivals': {'poisson': [{'lane': 'b', 'class': 'c', 'rate': 1}]}},
     "arrivals.poisson[0].lane must name a lane (a), got 'b'"),
    ({'arrivals': {'schedule': [{'t': -1, 'lane': 'a', 'class': 'c'}]}},
     'arrivals.schedule[0].t must be in [0, 1e+09] s'),
    ({'seed': 1.5}, 'seed must be an integer >= 0'),
    ({'lanes': [{'name': 'a', 'y': 0.0, 'direction': 1, 'speed': 3}]},
     'lanes[0].speed is not a known key'),
])
def test_validation_errors_are_one_line_naming_field_unit_value(patch, message):
    spec = {'lanes': [{'name': 'a', 'y': 0.0, 'direction': 1}],
            'classes': [{'name': 'c', 'preset': 'paper_hcm4', 'speed': 20.0}],
            'arrivals': {'schedule': [{'t': 0.0, 'lane': 'a', 'class': 'c'}]}}
    spec.update(patch)
    with pytest.raises(ValueError) as exc:
        parse_traffic(spec)
    text = str(exc.value)
    assert message in text and '\n' not in text


def test_lane_on_an_endless_road_needs_its_ends():
    from vload_ros.core.road import FlatRoad
    desc = parse_traffic({'lanes': [{'name': 'a', 'y': 0.0, 'direction': 1}],
                          'classes': [{'name': 'c', 'preset': 'paper_qcm', 'speed': 20.0}],
                          'arrivals': {'schedule': [{'t': 0.0, 'lane': 'a', 'class': 'c'}]}})
    with pytest.raises(ValueError, match=r'lanes\[a\].*give entry_x and exit_x'):
        lane_tracks(desc, FlatRoad())
