"""
Airborne vehicles in the group stepper: every step equals the vehicle's own Stepper run.

A ``car_full`` on a rough road (ISO 8608 class D) leaves the road often and stays in the air
for many steps. The group steps it in its airborne contact mode with that mode's exact step and
sends it to its Stepper only in the steps where a guard is crossed; force, contact, state and
the lift-off and landing counts must still be those of one Stepper per vehicle, over the whole
run.
"""
import numpy as np

from test_traffic import _stepper_run, DT
from vload_ros.core.road import iso8608
from vload_ros.core.traffic import parse_traffic, TrafficSim


def _desc():
    schedule = [{'t': 0.3 * i, 'lane': ('east', 'west')[i % 2], 'class': 'full'}
                for i in range(6)]
    return parse_traffic({
        'seed': 7,
        'lanes': [{'name': 'east', 'y': -1.75, 'direction': 1},
                  {'name': 'west', 'y': 1.75, 'direction': -1}],
        'classes': [{'name': 'full', 'preset': 'car_full', 'speed': 25.0,
                     'scatter': {'m_s': 0.1}}],
        'arrivals': {'schedule': schedule}})


def _drive(sim, steps):
    """Record force, contact, state and lift-offs per vehicle id, step by step."""
    rec = {}
    g = sim.group
    for k in range(steps):
        for i, v in enumerate(g.vehicles):
            w, n2 = v.model.n_wheels, 2 * v.model.n_dof
            r = rec.setdefault(v.vid, {'v': v, 'force': [], 'contact': [], 'state': []})
            r['force'].append(g.force[i, :w].copy())
            r['contact'].append(g.contact[i, :w].copy())
            r['state'].append(g.state[i, :n2].copy())
            r['lift_offs'] = g.lift_offs(i)
        if k + 1 < steps:
            sim.step()
    return rec


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def test_airborne_steps_in_the_group_equal_each_vehicles_stepper():
    road = iso8608('D', length=90.0, dx=0.05, seed=5)
    sim = TrafficSim(_desc(), road, DT)
    rec = _drive(sim, 4000)
    assert len(rec) == 6
    airborne_steps = lifted = 0
    for r in rec.values():
        ref = _stepper_run(r['v'], len(r['force']))
        c_ref, lifts, landings = ref['contact'], ref['lift_offs'], ref['landings']
        assert np.array_equal(np.array(r['contact']), c_ref), r['v']
        assert _rel(np.array(r['force']), ref['force']) <= 1e-12, r['v']
        assert _rel(np.array(r['state']), ref['state']) <= 1e-12, r['v']
        assert np.array_equal(r['lift_offs'], lifts)
        airborne_steps += int((~c_ref).any(axis=1).sum())
        lifted += int(lifts.sum())
        # A tyre lands after each lift-off but perhaps the last one.
        assert np.all((lifts - landings >= 0) & (lifts - landings <= 1))
    assert lifted > 20 and sim.lift_off_events == lifted
    # The steps in the air are mostly taken in the group, not on the Steppers.
    assert airborne_steps > 4 * sim.group.events


def test_run_takes_the_steps_of_step_bit_for_bit():
    """``TrafficSim.run`` (shared road lookups) gives every step of ``step``, bit for bit."""
    road = iso8608('D', length=90.0, dx=0.05, seed=5)
    one, many = TrafficSim(_desc(), road, DT), TrafficSim(_desc(), road, DT)
    batches = iter([1, 7, 10, 33, 2] * 200)
    while one.step_count < 5600:
        for _ in many.run(next(batches)):
            one.step()
            a, b = one.loads(), many.loads()
            assert a.t == b.t
            for x, y in ((one.entered, many.entered), (one.left, many.left)):
                assert [v.vid for v in x] == [v.vid for v in y]
            for name in ('vehicle', 'wheel', 'x', 'y', 'z', 'force', 'contact'):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name
            assert np.array_equal(one.group.state, many.group.state)
    assert one.left_total == many.left_total == 6 and one.lift_off_events == many.lift_off_events
